# GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
# Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
# Source model: derivation/presets/paper.toml, sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
# Builds the static and shared library and the example from the sources here.
CC ?= cc
CFLAGS ?= -std=c99 -pedantic -Wall -Wextra -Werror -O2 -fno-math-errno
SOURCES = ehb_controller.c ehb_controller_f32.c ehb_api.c ehb_api_f32.c ehb_simulate.c
OBJECTS = $(SOURCES:.c=.o)
HEADERS = $(wildcard *.h)

all: libehb.a libehb.so example_main

%.o: %.c $(HEADERS)
	$(CC) $(CFLAGS) -fPIC -c $< -o $@

libehb.a: $(OBJECTS)
	$(AR) rcs $@ $(OBJECTS)

libehb.so: $(OBJECTS)
	$(CC) -shared -o $@ $(OBJECTS) -lm

example_main: example_main.c libehb.a $(HEADERS)
	$(CC) $(CFLAGS) -o $@ example_main.c libehb.a -lm

clean:
	rm -f $(OBJECTS) libehb.a libehb.so example_main

.PHONY: all clean
