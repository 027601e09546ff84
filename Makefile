# ActiveAero: the two commands a user needs.
#   make run   install missing packages, build the release preset, run the default scenario, then design a
#              controller for the high-fidelity car and check the specification for it and the seed
#   make test  install missing packages, build, run the whole suite, then again under ASan+UBSan
#   make fuzz  install clang-14 + libFuzzer, build tests/fuzz (ASan+UBSan), run each harness FUZZ_SECONDS
#   make cluster-test  install Slurm + MUNGE, start a private one-node Slurm, run docs/cluster.md's recipes
#   make bench-compare  the seed closed loop against SciPy's solve_ivp, side by side (bench/compare_scipy.py)
#   make docs  regenerate the parameter tables of README.md and docs/high_fidelity.md from the descriptors
#   make install PREFIX=P  build (release) and install libraries, headers, driver, CMake package, Python module into P
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
OUT  ?= out
FUZZ_SECONDS ?= 60
FUZZ_SEED ?= 1
FUZZ_HARNESSES = config coefficients csv
PREFIX ?= /usr/local

.PHONY: run test deps build build-dev test-release test-dev bench bench-compare docs fuzz fuzz-deps build-fuzz clean install
.PHONY: cluster-deps cluster-test

deps:
	@bash scripts/install-deps.sh
	@bash scripts/build-sundials.sh

build: deps
	@cmake --preset release >/dev/null
	@cmake --build --preset release -j $(JOBS)

build-dev: deps
	@cmake --preset dev >/dev/null
	@cmake --build --preset dev -j $(JOBS)

# After the seed reproduction: a controller designed for the high-fidelity car, and the report's
# specification checked on the nonlinear car for the seed's double notch and for the design.
run: build
	@./build/bin/activeaero trim
	@./build/bin/activeaero linearize
	@./build/bin/activeaero simulate -o $(OUT)
	@./build/bin/activeaero design -c configs/high-fidelity.toml $(shell cat configs/high-fidelity-design.args) -o $(OUT)/design
	@./build/bin/activeaero study spec -c configs/high-fidelity.toml -o $(OUT)/spec-seed
	@./build/bin/activeaero study spec -c configs/high-fidelity.toml -c $(OUT)/design/controller.toml -o $(OUT)/spec-designed

test-release: build
	@ctest --preset release -j $(JOBS)

test-dev: build-dev
	@ctest --preset dev -j $(JOBS)

test: test-release test-dev

docs: build
	@./build/bin/activeaero config update-docs README.md docs/high_fidelity.md

fuzz-deps:
	@bash scripts/install-fuzz-deps.sh

build-fuzz: deps fuzz-deps
	@cmake --preset fuzz >/dev/null
	@cmake --build --preset fuzz -j $(JOBS)

# Each harness runs FUZZ_SECONDS on its seed corpus (tests/fuzz/corpus/<harness>, read only); what
# it discovers goes to build-fuzz/corpus/<harness>, a crashing input to build-fuzz/crashes/. The
# first crash stops the run with a non-zero status. FUZZ_SEED fixes libFuzzer's mutation sequence
# (default 1, so that CI's short run is reproducible); FUZZ_SEED=0 draws a random one.
fuzz: build-fuzz
	@for h in $(FUZZ_HARNESSES); do \
	  mkdir -p build-fuzz/corpus/$$h build-fuzz/crashes && \
	  echo "fuzz: $$h for $(FUZZ_SECONDS) s" && \
	  ./build-fuzz/bin/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -seed=$(FUZZ_SEED) -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
	    -artifact_prefix=build-fuzz/crashes/$$h- build-fuzz/corpus/$$h tests/fuzz/corpus/$$h \
	    > build-fuzz/fuzz_$$h.log 2>&1 || { tail -n 60 build-fuzz/fuzz_$$h.log; exit 1; }; \
	  grep -E '^#[0-9]+[[:space:]]+DONE' build-fuzz/fuzz_$$h.log; \
	done

cluster-deps:
	@bash scripts/install-cluster-deps.sh

# docs/cluster.md for real: a private single-node Slurm on localhost (scripts/slurm/local-cluster.sh,
# state in build/slurm-local), a 3-shard study submitted with scripts/slurm/submit-study.sh, its
# merged output compared byte for byte with an unsharded run, then the GNU parallel recipe; the
# daemons are stopped on every exit path.
cluster-test: build cluster-deps
	@bash scripts/slurm/cluster-test.sh

install: build
	@cmake --install build --prefix $(PREFIX)

bench: build
	@./build/bin/activeaero-bench

# Debian's python3 (the scipy package is built for it), not whatever python3 comes first on PATH.
bench-compare: build
	@bash scripts/install-deps.sh python3-scipy
	@/usr/bin/python3 bench/compare_scipy.py --build build --scaling

clean:
	rm -rf build build-dev build-fuzz $(OUT)
