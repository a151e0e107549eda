# xcsf-arm: the two entry points of the README, and the pieces they are made of.
#   make run    install what is missing, build (Release), run the main job
#   make test-fast  the unit tests only (label fast, well under a minute)
#   make test   install what is missing, build, run every test (Release, then ASan+UBSan), then
#               the parallel scheduler's tests (label "parallel") under ThreadSanitizer, then
#               fuzz the manifest and arm-file parsers for 15 s each (libFuzzer)
# Run ./scripts/setup.sh first on a machine without make (the README's commands do).

JOBS ?= $(shell nproc)
CTEST_ARGS ?=

.PHONY: setup build run reference test test-fast test-release test-asan test-tsan test-fuzz fuzz bench format format-check clean

setup:
	bash scripts/setup.sh

build: setup
	cmake --preset release
	cmake --build --preset release -j $(JOBS)

run: build
	bash scripts/run_main_job.sh

# The files written from the option descriptions: the manifest's JSON Schema and docs/OPTIONS.md.
reference: build
	./build/release/cli/xcsf-arm schema > configs/manifest.schema.json
	./build/release/cli/xcsf-arm options > docs/OPTIONS.md

# Each stage's wall time is recorded and printed at the end (scripts/timed.sh), also after a failure.
test: setup
	@bash scripts/timed.sh --reset
	@bash scripts/timed.sh release $(MAKE) --no-print-directory test-release || { bash scripts/timed.sh --report; exit 1; }
	@bash scripts/timed.sh asan $(MAKE) --no-print-directory test-asan || { bash scripts/timed.sh --report; exit 1; }
	@bash scripts/timed.sh tsan $(MAKE) --no-print-directory test-tsan || { bash scripts/timed.sh --report; exit 1; }
	@bash scripts/timed.sh fuzz $(MAKE) --no-print-directory test-fuzz || { bash scripts/timed.sh --report; exit 1; }
	@bash scripts/timed.sh --report

test-release: build
	ctest --preset release $(CTEST_ARGS)

# The unit tests alone (ctest label fast), for the edit-compile-test loop.
test-fast: build
	ctest --preset fast $(CTEST_ARGS)

test-asan: setup
	cmake --preset asan
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan $(CTEST_ARGS)

# Only what runs threads: the scheduler's engine and end-to-end tests, the retest (and the binary
# they run).
test-tsan: setup
	cmake --preset tsan
	cmake --build --preset tsan -j $(JOBS) --target xcsf-arm study_test study_cli_test retest_test
	ctest --preset tsan -L parallel $(CTEST_ARGS)

# The parsers of user input under libFuzzer (clang, ASan + UBSan): FUZZ_SECONDS per target.
FUZZ_SECONDS ?= 15
test-fuzz: setup
	bash scripts/fuzz.sh $(FUZZ_SECONDS)

# A long fuzzing session: make fuzz FUZZ_SECONDS=300
fuzz: test-fuzz

bench: build
	bash scripts/bench.sh

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

format-check:
	clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf build
