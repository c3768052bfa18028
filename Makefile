# lce.h -- build the drivers, examples, tests and benchmarks with plain cc.
#   make            drivers and examples into bin/
#   make test       build and run the test suite (last line: "N passed, N failed")
#   make bench      speed and "what accuracy costs in time" tables
#   make validate   long validations against the paper (minutes)
#   make run        the main job: a default FEM scene with its pictures
#   make tables     the W_R2 tables of the Supplement's Table S1 cells into tables/ (cached; hours)
#   OPENMP=0|1      force OpenMP off/on (default: on if the compiler can link it)
#   SAN=1           build with -fsanitize=address,undefined
#   O0=1            build with -O0 -g
#   make install PREFIX=/usr/local   lce.h to PREFIX/include, the drivers to PREFIX/bin,
#                   lce.pc to PREFIX/lib/pkgconfig (DESTDIR is honoured); make uninstall removes them
CC ?= cc
PREFIX ?= /usr/local
DESTDIR ?=
CXX ?= c++
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic
LDLIBS = -lm
OPENMP ?= auto

ifeq ($(OPENMP),auto)
OPENMP := $(shell printf '#include <omp.h>\nint main(void){return omp_get_max_threads()>0?0:1;}\n' | \
	$(CC) -fopenmp -x c - -o /dev/null >/dev/null 2>&1 && echo 1 || echo 0)
endif
ifeq ($(OPENMP),1)
OMPFLAGS = -fopenmp
endif
ifeq ($(SAN),1)
CFLAGS += -fsanitize=address,undefined -fno-omit-frame-pointer -g
LDFLAGS += -fsanitize=address,undefined
endif
ifeq ($(O0),1)
CFLAGS += -O0 -g
endif

ALLFLAGS = $(CFLAGS) $(OMPFLAGS) -I.
DRIVERS  = $(patsubst drivers/%.c,bin/%,$(wildcard drivers/*.c))
EXAMPLES = $(patsubst examples/%.c,bin/%,$(wildcard examples/*.c))
TESTS    = $(patsubst tests/%.c,build/%,$(wildcard tests/test_*.c))
BENCHES  = $(patsubst tests/%.c,build/%,$(wildcard tests/bench_*.c))
VALIDS   = $(patsubst tests/%.c,build/%,$(wildcard tests/validate_*.c))

all: $(DRIVERS) $(EXAMPLES)




# the drivers and examples share one compiled implementation of lce.h (LCE_LINKED: each then
# compiles only its own code); built alone with plain cc, each still includes the implementation
build/lce.o: lce.h | build
	$(CC) $(ALLFLAGS) -DLCE_IMPLEMENTATION -x c -c -o $@ lce.h
bin/%: drivers/%.c drivers/lce_cli.h drivers/lce_scene.h lce.h build/lce.o | bin
	$(CC) $(ALLFLAGS) -DLCE_LINKED -o $@ $< build/lce.o $(LDFLAGS) $(LDLIBS)
bin/%: examples/%.c lce.h build/lce.o | bin
	$(CC) $(ALLFLAGS) -DLCE_LINKED -o $@ $< build/lce.o $(LDFLAGS) $(LDLIBS)
build/%: tests/%.c tests/harness.h tests/drv.h lce.h $(wildcard drivers/*.c drivers/*.h) | build
	$(CC) $(ALLFLAGS) -o $@ $< $(LDFLAGS) $(LDLIBS)
bin build:
	@mkdir -p $@
build/test_drivers build/test_fuzz: tests/drv.h

# build checks: LCE_STATIC in two translation units, the header as C++
build/static_check: tests/static_a.c tests/static_b.c lce.h | build
	$(CC) $(ALLFLAGS) -DLCE_STATIC -o $@ tests/static_a.c tests/static_b.c $(LDFLAGS) $(LDLIBS)
build/cxx_check: tests/cxx_check.cpp lce.h | build
	@if command -v $(CXX) >/dev/null 2>&1; then \
	  $(CXX) -O1 -Wall -Wextra -pedantic -I. -o $@ tests/cxx_check.cpp $(LDFLAGS) $(LDLIBS); \
	else printf '#!/bin/sh\necho "no C++ compiler: skipped"\necho "0 passed, 0 failed"\n' > $@; chmod +x $@; fi

# tools/: analysis programs of the validation (built with the tests, which exercise them)
build/crease_branches: tools/crease_branches.c lce.h | build
	$(CC) $(ALLFLAGS) -o $@ $< $(LDFLAGS) $(LDLIBS)

test: all $(TESTS) build/static_check build/cxx_check build/crease_branches
	@sh tests/run.sh $(TESTS) build/static_check build/cxx_check

bench: all $(BENCHES)
	@for b in $(BENCHES); do echo "== $$b"; ./$$b || exit 1; done

validate: all $(VALIDS) build/test_output
	@for v in $(VALIDS); do echo "== $$v"; ./$$v || exit 1; done
	@./build/test_output > /dev/null && if command -v python3 >/dev/null 2>&1; then \
	  python3 tests/check_png.py build/test_output_map.png build/test_output_field.png build/test_output_rgb.png; \
	 else echo "no python3: PNG cross-check skipped"; fi

run: all
	@mkdir -p out
	@if [ -f scenes/default.scene ]; then ./bin/lce-fem scenes/default.scene; \
	 else for e in $(EXAMPLES); do echo "== $$e"; ./$$e || exit 1; done; fi

# W_R2 tables of Table S1 (lambda_s,alpha), each seeded by its W_R1 table; cached in tables/
# (not committed: 8.5 MB each); the shipped default (2, 0.05) is copied from data/.
TABLE_CELLS = 1.44,0.05 1.71,0.05 2,0.05 2.15,0.05 2.15,0.15 2.15,0.3
tables: bin/lce-relax bin/lce-smooth
	@mkdir -p tables
	@for c in $(TABLE_CELLS); do ls=$${c%,*}; a=$${c#*,}; n=tables/r2_ls$${ls}_a$${a}.lcet; \
	  if [ -f $$n ]; then echo "$$n: cached"; continue; fi; \
	  if [ "$$c" = "2,0.05" ]; then cp data/r2_ls2_a0.05.lcet $$n; echo "$$n: copied from data/"; continue; fi; \
	  s=$$(date +%s); \
	  ./bin/lce-relax -q --order 1 --lambda-s $$ls --alpha $$a -o tables/r1_ls$${ls}_a$${a}.lcet || exit 1; \
	  ./bin/lce-relax -q --lambda-s $$ls --alpha $$a --seed-table tables/r1_ls$${ls}_a$${a}.lcet -o $$n || exit 1; \
	  echo "$$n: built in $$(( $$(date +%s) - s )) s" | tee -a tables/build.log; \
	  ./bin/lce-relax --info $$n >> tables/build.log || exit 1; \
	done
	@for c in $(TABLE_CELLS); do ls=$${c%,*}; a=$${c#*,}; n=tables/r2_ls$${ls}_a$${a}; \
	  if [ -f $$n.lces ]; then echo "$$n.lces: cached"; continue; fi; \
	  if [ "$$c" = "2,0.05" ]; then cp data/r2_ls2_a0.05.lces $$n.lces; echo "$$n.lces: copied from data/"; continue; fi; \
	  s=$$(date +%s); \
	  ./bin/lce-smooth -q $$n.lcet -o $$n.lces > $$n.fit.log 2>&1 || { cat $$n.fit.log; exit 1; }; \
	  echo "$$n.lces: fitted in $$(( $$(date +%s) - s )) s; $$(grep -h 'residuals' $$n.fit.log)" | tee -a tables/build.log; \
	done

# install: the header (the whole library), the four drivers and a pkg-config file
VERSION = $(shell sed -n '1s/.* - v\([0-9][0-9.]*\) - .*/\1/p' lce.h)
INSTALL_DRIVERS = $(patsubst drivers/%.c,%,$(wildcard drivers/*.c))
install: all
	mkdir -p '$(DESTDIR)$(PREFIX)/include' '$(DESTDIR)$(PREFIX)/bin' '$(DESTDIR)$(PREFIX)/lib/pkgconfig'
	cp lce.h '$(DESTDIR)$(PREFIX)/include/lce.h'
	for d in $(INSTALL_DRIVERS); do cp bin/$$d '$(DESTDIR)$(PREFIX)/bin/'$$d || exit 1; done
	printf 'prefix=%s\nincludedir=$${prefix}/include\n\nName: lce\nDescription: single-header library for liquid crystal elastomer mechanics (define LCE_IMPLEMENTATION in one file)\nVersion: %s\nCflags: -I$${includedir}\nLibs: -lm\n' \
	  '$(PREFIX)' '$(if $(VERSION),$(VERSION),0)' > '$(DESTDIR)$(PREFIX)/lib/pkgconfig/lce.pc'
uninstall:
	rm -f '$(DESTDIR)$(PREFIX)/include/lce.h' '$(DESTDIR)$(PREFIX)/lib/pkgconfig/lce.pc'
	for d in $(INSTALL_DRIVERS); do rm -f '$(DESTDIR)$(PREFIX)/bin/'$$d; done

# the seeded fuzz test alone, longer: make fuzz FUZZ_SECONDS=60 FUZZ_SEED=7
fuzz: all build/test_fuzz
	./build/test_fuzz

clean:
	rm -rf bin build


.PHONY: all test bench validate run tables clean install uninstall fuzz
