# GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
# Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
# Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
# Builds the libraries CMakeLists.txt builds, under the same names (static and shared),
# and the example: libehb_controller (double), libehb_controller_f32 (single
# precision), libehb_simulate (closed-loop runs; needs both).
CC ?= cc
CFLAGS ?= -std=c99 -pedantic -Wall -Wextra -Werror -O2 -fno-math-errno
HEADERS = $(wildcard *.h)
CONTROLLER = ehb_controller.o ehb_api.o ehb_digest.o
CONTROLLER_F32 = ehb_controller_f32.o ehb_api_f32.o ehb_digest.o
SIMULATE = ehb_simulate.o
LIBRARIES = libehb_controller libehb_controller_f32 libehb_simulate

all: $(LIBRARIES:=.a) $(LIBRARIES:=.so) example_main

%.o: %.c $(HEADERS)
	$(CC) $(CFLAGS) -fPIC -c $< -o $@

libehb_controller.a: $(CONTROLLER)
libehb_controller_f32.a: $(CONTROLLER_F32)
libehb_simulate.a: $(SIMULATE)
%.a:
	$(AR) rcs $@ $^

libehb_controller.so: $(CONTROLLER)
libehb_controller_f32.so: $(CONTROLLER_F32)
libehb_simulate.so: $(SIMULATE) libehb_controller.so libehb_controller_f32.so
	$(CC) -shared -o $@ $(SIMULATE) -L. -lehb_controller -lehb_controller_f32 -lm
%.so:
	$(CC) -shared -o $@ $^ -lm

example_main: example_main.c libehb_simulate.a libehb_controller.a libehb_controller_f32.a $(HEADERS)
	$(CC) $(CFLAGS) -o $@ example_main.c libehb_simulate.a libehb_controller.a \
	  libehb_controller_f32.a -lm

clean:
	rm -f *.o $(LIBRARIES:=.a) $(LIBRARIES:=.so) example_main

.PHONY: all clean
