# mimic — build, test, demo, bench, install.
# `make` builds build/libmimic.a, build/libmimic.so and build/mimic.
PREFIX ?= /usr/local
CC ?= cc
BUILD ?= build
PKGS := assimp libcjson libpng lapacke openblas nettle
# -Wno-missing-field-initializers: `mimic_error e = {{0}}` zeroes the fields
# after msg too (C11 6.7.9), which is what every caller means.
# -fvisibility=hidden: libmimic.so exports only what include/mimic.h marks
# MIMIC_API; the CLI, tests, bench and fuzzers link libmimic.a, internals too.
CFLAGS_BASE := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -Wall -Wextra -Werror \
  -Wno-missing-field-initializers -fPIC -fvisibility=hidden -pthread -Iinclude -Isrc $(shell pkg-config --cflags $(PKGS) 2>/dev/null) \
  -I/usr/include/suitesparse
OPT ?= -O2 -g
CFLAGS += $(CFLAGS_BASE) $(OPT)
LDLIBS := $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lembree3 -lcholmod -lmeshoptimizer -lm -pthread

LIB_SRC := $(sort $(shell find src -name '*.c' -not -path 'src/cli/*'))
CLI_SRC := $(sort $(wildcard src/cli/*.c))
TEST_SRC := $(sort $(wildcard tests/test_*.c))
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
CLI_OBJ := $(CLI_SRC:%.c=$(BUILD)/obj/%.o)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)

.PHONY: all deps test test-unit test-asan test-interop test-browser test-slurm demo bench install clean data \
  fuzz fuzz-build
all: $(BUILD)/libmimic.a $(BUILD)/libmimic.so $(BUILD)/mimic

$(BUILD)/obj/%.o: %.c include/mimic.h
	@mkdir -p $(dir $@)
	@echo "  CC  $<"
	@$(CC) $(CFLAGS) -MMD -MP -c $< -o $@
-include $(LIB_OBJ:.o=.d) $(CLI_OBJ:.o=.d)

$(BUILD)/libmimic.a: $(LIB_OBJ)
	@rm -f $@
	@echo "  AR  $@"
	@ar rcs $@ $^
$(BUILD)/libmimic.so: $(LIB_OBJ)
	@echo "  LD  $@"
	@$(CC) -shared -o $@ $^ $(LDLIBS)
$(BUILD)/mimic: $(CLI_OBJ) $(BUILD)/libmimic.a
	@echo "  LD  $@"
	@$(CC) $(CFLAGS) -o $@ $(CLI_OBJ) $(BUILD)/libmimic.a $(LDLIBS)
$(BUILD)/tests/%: tests/%.c $(wildcard tests/*.h) $(BUILD)/libmimic.a
	@mkdir -p $(dir $@)
	@echo "  LD  $@"
	@$(CC) $(CFLAGS) -o $@ $< $(BUILD)/libmimic.a $(LDLIBS)

# The replay of the fuzz corpus and regressions links the harnesses too.
FUZZ_SRC := $(sort $(wildcard fuzz/fuzz_*.c))
$(BUILD)/tests/test_fuzz_replay: tests/test_fuzz_replay.c tests/check.h fuzz/fuzz.h $(FUZZ_SRC) \
  $(BUILD)/libmimic.a
	@mkdir -p $(dir $@)
	@echo "  LD  $@"
	@$(CC) $(CFLAGS) -DMIMIC_FUZZ_REPLAY -Ifuzz -o $@ $< $(FUZZ_SRC) $(BUILD)/libmimic.a $(LDLIBS)

# libFuzzer (clang) on every hand-written parser: build-fuzz/fuzz_NAME from
# fuzz/fuzz_NAME.c, run by scripts/fuzz.sh for FUZZ_SECONDS each from
# fuzz/corpus/NAME/ (FUZZ_TARGETS="obj ply" picks some); --wrap: see fuzz/fuzz.h.
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= $(FUZZ_SRC:fuzz/fuzz_%.c=%)
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
fuzz-build:
	@scripts/deps.sh fuzz
	@$(MAKE) --no-print-directory BUILD=build-fuzz CC=clang \
	  OPT="-O1 -g -fsanitize=fuzzer-no-link $(FUZZ_SAN)" $(FUZZ_TARGETS:%=build-fuzz/fuzz_%)
build-fuzz/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz.h build-fuzz/libmimic.a
	@echo "  LD  $@"
	@$(CC) $(CFLAGS) -fsanitize=fuzzer -Wl,--wrap=mimic_read_file -o $@ $< build-fuzz/libmimic.a $(LDLIBS)
fuzz: fuzz-build
	@FUZZ_SECONDS=$(FUZZ_SECONDS) scripts/fuzz.sh $(FUZZ_TARGETS)

deps:
	@scripts/deps.sh test && scripts/npm-deps.sh
data: deps
	@scripts/fetch-data.sh

# Unit and data tests, then the same under ASan+UBSan, then Blender interop
# and the browser test. The last line is the summed "N passed, N failed".
test: data
	@$(MAKE) --no-print-directory all $(TEST_BIN)
	@$(MAKE) --no-print-directory BUILD=build-asan OPT="-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all" all $(TEST_BIN:$(BUILD)/%=build-asan/%)
	@scripts/run-tests.sh

test-unit: all $(TEST_BIN)
	@ASAN=0 scripts/run-tests.sh

test-interop:
	@scripts/deps.sh interop
	@$(MAKE) --no-print-directory all
	@tests/interop/run.sh

# mimic batch --slurm against a single-node Slurm started locally (as root).
test-slurm:
	@scripts/deps.sh slurm && scripts/fetch-data.sh
	@$(MAKE) --no-print-directory all
	@scripts/test-slurm.sh

# Targets that install first build through a sub-make: a prerequisite
# (`demo: all`) would compile before, or with -j beside, the install.
demo:
	@scripts/deps.sh demo && scripts/npm-deps.sh && scripts/fetch-data.sh
	@$(MAKE) --no-print-directory all
	@scripts/demo.sh

# bench_mimic, then Blender's deformers on the same meshes (bench/peers.py)
# beside its numbers; the peers are skipped, saying why, without Blender.
bench:
	@scripts/deps.sh demo && scripts/fetch-data.sh
	@$(MAKE) --no-print-directory $(BUILD)/bench_mimic
	@rm -rf $(BUILD)/bench && mkdir -p $(BUILD)/bench
	@$(BUILD)/bench_mimic --export $(BUILD)/bench
	@if ! command -v blender >/dev/null; then \
	  echo "bench peers: skipped, blender is not installed (scripts/deps.sh interop installs it)"; \
	else \
	  out=$$(blender -b --factory-startup --python-exit-code 1 -P bench/peers.py -- $(BUILD)/bench 2>&1); rc=$$?; \
	  printf '%s\n' "$$out" | grep -E '^(bench |peer|surface_deform|armature_auto)'; \
	  [ $$rc -eq 0 ] || { printf '%s\n' "$$out" | tail -n 20; exit 1; }; \
	fi
$(BUILD)/bench_mimic: bench/bench.c bench/refine.c bench/refine.h $(BUILD)/libmimic.a
	@echo "  LD  $@"
	@$(CC) $(CFLAGS) -o $@ bench/bench.c bench/refine.c $(BUILD)/libmimic.a $(LDLIBS)

install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 include/mimic.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(BUILD)/libmimic.a $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(BUILD)/libmimic.so $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(BUILD)/mimic $(DESTDIR)$(PREFIX)/bin/
	install -d $(DESTDIR)$(PREFIX)/share/mimic/viewer
	install -m 644 viewer/index.html viewer/viewer.js $(DESTDIR)$(PREFIX)/share/mimic/viewer/
	@scripts/npm-deps.sh
	install -d $(DESTDIR)$(PREFIX)/share/mimic/three
	install -m 644 node_modules/three/build/three.core.js node_modules/three/build/three.module.js \
	  node_modules/three/LICENSE $(DESTDIR)$(PREFIX)/share/mimic/three/
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|0.1.0|' mimic.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/mimic.pc

clean:
	rm -rf build build-asan build-fuzz
