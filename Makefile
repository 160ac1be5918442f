# tandem: the two commands of the README, on a fresh Debian 12 machine (as root, apt reachable):
#   make demo   set up everything (apt packages, configure, build) and run the main job on bundled data
#   make test   set up everything and run the whole test suite (also under ASan + UBSan, and a short
#               run of every libFuzzer target: fuzz/README.md)
#   make fuzz   a longer fuzzing run of every target (FUZZ_SECONDS each, default 600)
#   make report replay the presets over bundled recordings and render build/report/index.html (docs/replay.md)
#   make firmware  cross-build the core for a Cortex-M4F, run it on QEMU (netduinoplus2), compare with
#                  the host float build, print sizes and instructions per step (docs/firmware.md)
# Both are idempotent and fast when nothing changed.

BUILD        ?= build
BUILD_ASAN   ?= build-asan
BUILD_FUZZ   ?= build-fuzz
FUZZ_SECONDS ?= 600
JOBS         ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS  ?=
GENERATOR    := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")
SETUP_STAMP  := $(BUILD)/.setup-$(shell cat scripts/setup.sh | cksum | cut -d' ' -f1)

.PHONY: all setup configure build demo test test-release test-asan test-fuzz fuzz bench report firmware clean

all: build

$(SETUP_STAMP): scripts/setup.sh
	@mkdir -p $(BUILD)
	bash scripts/setup.sh
	@rm -f $(BUILD)/.setup-*
	@touch $@

setup: $(SETUP_STAMP)

$(BUILD)/CMakeCache.txt: $(SETUP_STAMP)
	cmake -S . -B $(BUILD) $(GENERATOR) -DCMAKE_BUILD_TYPE=Release -DTANDEM_WERROR=ON $(CMAKE_FLAGS)

$(BUILD_ASAN)/CMakeCache.txt: $(SETUP_STAMP)
	cmake -S . -B $(BUILD_ASAN) $(GENERATOR) -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" -DTANDEM_WERROR=ON \
	  -DTANDEM_SANITIZE=ON -DTANDEM_BUILD_BENCH=OFF $(CMAKE_FLAGS)

# libFuzzer needs clang; only the readers and their libraries are built there (fuzz/CMakeLists.txt)
$(BUILD_FUZZ)/CMakeCache.txt: $(SETUP_STAMP)
	CC=clang CXX=clang++ cmake -S . -B $(BUILD_FUZZ) $(GENERATOR) -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" \
	  -DTANDEM_FUZZ=ON -DTANDEM_BUILD_TESTS=OFF -DTANDEM_BUILD_BENCH=OFF -DTANDEM_BUILD_APPS=OFF $(CMAKE_FLAGS)

configure: $(BUILD)/CMakeCache.txt

build: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	./$(BUILD)/tandem demo --force

test-release: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: $(BUILD_ASAN)/CMakeCache.txt
	cmake --build $(BUILD_ASAN) -j $(JOBS)
	cd $(BUILD_ASAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS)

# a few seconds of fuzzing per target (fuzz/README.md); `make fuzz` is the long run
test-fuzz: $(BUILD_FUZZ)/CMakeCache.txt
	cmake --build $(BUILD_FUZZ) -j $(JOBS) --target tandem_fuzz
	cd $(BUILD_FUZZ) && ctest --output-on-failure -j $(JOBS) -L fuzz

fuzz: $(BUILD_FUZZ)/CMakeCache.txt
	cmake --build $(BUILD_FUZZ) -j $(JOBS) --target tandem_fuzz
	cd $(BUILD_FUZZ) && TANDEM_FUZZ_SECONDS=$(FUZZ_SECONDS) ctest --output-on-failure -V -L fuzz -j 1 | grep -E "executions|findings|Failed|tests passed"

test: test-release test-asan test-fuzz

bench: build
	./$(BUILD)/bench/tandem_bench

REPORT_RUNS := clme_motion3 mlcm_motion3 fsm_motion3 mlcm_schreiber
report: build
	./$(BUILD)/tandem replay --params preset:clme/vallery2009_level --trial data:btk_plugingait/PiG_Motion3_FF_angles.csv --prosthetic-side left --out $(BUILD)/runs/clme_motion3 --force
	./$(BUILD)/tandem replay --params preset:mlcm/lv2024_subject1 --trial data:btk_plugingait/PiG_Motion3_FF.c3d --prosthetic-side left --out $(BUILD)/runs/mlcm_motion3 --force
	./$(BUILD)/tandem replay --params preset:fsm/default_knee --trial data:btk_plugingait/PiG_Motion3_FF_angles.csv --prosthetic-side left --out $(BUILD)/runs/fsm_motion3 --force
	./$(BUILD)/tandem replay --params preset:mlcm/lv2024_subject1 --trial data:schreiber2019_subset/2014001_C4_05_ik.mot --prosthetic-side left --out $(BUILD)/runs/mlcm_schreiber --force
	./$(BUILD)/tandem report $(addprefix $(BUILD)/runs/,$(REPORT_RUNS)) --out $(BUILD)/report --force

firmware: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tandem_fwref tandem_fw_data
	JOBS=$(JOBS) bash tests/firmware/run_firmware_test.sh . $(BUILD)

clean:
	rm -rf $(BUILD) $(BUILD_ASAN) $(BUILD_FUZZ)
