# stereocal: the two commands are `make demo` and `make test` (README.md).
BUILD      ?= build
BUILD_TYPE ?= Release
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=
CTEST_ARGS ?=

.PHONY: setup build test unit lint demo clean

setup:
	./tools/setup.sh

build: setup
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_ARGS)
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 1500 $(CTEST_ARGS)

# Unit tests only (seconds).
unit: setup
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_ARGS)
	cmake --build $(BUILD) -j $(JOBS) --target unit_tests
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L unit $(CTEST_ARGS)

# Formatting and static analysis (tools/lint.sh, docs/development.md "Lint"): clang-format on every
# C++ file, clang-tidy on the production files changed since origin/main (LINT_ARGS=--all: all).
# Configures the build folder only for its compile_commands.json; nothing is compiled.
lint: setup
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_ARGS)
	BUILD=$(BUILD) JOBS=$(JOBS) ./tools/lint.sh $(LINT_ARGS)

demo: build
	$(BUILD)/bin/stereocal demo --out demo-out $(DEMO_ARGS)

clean:
	rm -rf $(BUILD) build-asan
