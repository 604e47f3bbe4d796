# The two Quick-start commands (make demo, make test) and the daily ones. Each installs missing
# Debian packages first (docker/install-deps.sh), then configures and builds the CMake preset.
PRESET ?= release
BUILD_DIR := build/$(PRESET)
JOBS ?= $(shell nproc)
export JOBS

.PHONY: all deps build test demo run bench fuzz fuzz-short image image-test format lint clean

all: build

deps:
	@docker/install-deps.sh

build: deps
	@docker/build.sh $(PRESET)

# The suite, then every libFuzzer target for FUZZ_SHORT_SECONDS on the seeds this build wrote
# (fuzz-short: its own clang build of the parsers alone, build/fuzz).
test: build
	ctest --preset $(PRESET)
	@$(MAKE) --no-print-directory fuzz-short

demo: build
	@docker/demo.sh $(BUILD_DIR)

run: build
	$(BUILD_DIR)/bin/rivetd

bench: build
	@tests/bench/run.sh $(BUILD_DIR)

# The libFuzzer targets (tests/fuzz), built by their own preset, each run FUZZ_SECONDS (60).
fuzz: deps
	@docker/build.sh fuzz
	@tests/fuzz/run.sh build/fuzz

# The same briefly, as make test runs them: the targets alone (no seed writer: the seeds come
# from $(BUILD_DIR)), each for FUZZ_SHORT_SECONDS, JOBS at a time, from a fresh corpus (as CI's
# fresh clone has), so that the time stays what it was.
FUZZ_SHORT_SECONDS ?= 20
fuzz-short: deps
	@docker/build.sh fuzz fuzz-targets
	@FUZZ_SECONDS=$(FUZZ_SHORT_SECONDS) FUZZ_JOBS=$(JOBS) FUZZ_SEEDS=$(BUILD_DIR)/fuzz/seeds FUZZ_FRESH_CORPUS=1 \
	  tests/fuzz/run.sh build/fuzz

# The runtime and test images (docker/image.sh; podman where no Docker daemon answers), and the
# containers run as an operator would (docker/image-test.sh). Not part of test: tens of minutes.
image:
	@docker/image.sh

image-test:
	@docker/image-test.sh

SOURCES = $(shell git ls-files '*.h' '*.cc')

format:
	clang-format -i $(SOURCES)

lint: build
	clang-format --dry-run --Werror $(SOURCES)
	clang-tidy -p $(BUILD_DIR) --quiet $(filter %.cc,$(SOURCES))

clean:
	rm -rf build
