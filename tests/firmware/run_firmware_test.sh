#!/usr/bin/env bash
# The tandem core on a Cortex-M4F (docs/firmware.md): cross-builds the firmware image
# (cmake/arm-none-eabi.cmake, firmware/), runs it on QEMU's netduinoplus2 (STM32F405) and compares its
# outputs with the host float build sample by sample (tandem_fwref). Two cross builds:
#   firmware-arm        MinSizeRel (-Os), GCC's default -ffp-contract=fast (fused multiply-add): the
#                       MCU configuration; within tol = 1e-5 x max(1, channel max); sizes from it
#   firmware-arm-exact  Release (-O3, as the host), -ffp-contract=off: bit-identical to the host
# and prints the flash/RAM sizes of each controller and the instructions per step of both.
#   usage: run_firmware_test.sh SOURCE_DIR HOST_BUILD_DIR
# Exit 77 (ctest: skipped) only when the cross tools are not installed.
set -euo pipefail
SRC=$(cd "$1" && pwd)
BIN=$(cd "$2" && pwd)
HOST=$BIN/firmware-host
JOBS=${JOBS:-2}
SHIFT=10   # QEMU -icount: 2^10 ns of virtual time per instruction (exact instruction counts)

skip() { echo "SKIPPED: $* (scripts/setup.sh installs gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)"; exit 77; }
for tool in arm-none-eabi-gcc arm-none-eabi-g++ arm-none-eabi-size qemu-system-arm; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool not found"
done
echo '#include <cmath>' | arm-none-eabi-g++ -x c++ -fsyntax-only - 2>/dev/null || skip "arm-none-eabi C++ headers (<cmath>) missing"
[ -f "$HOST/fw_data_all.cpp" ] && [ -x "$HOST/tandem_fwref" ] || { echo "FAIL: $HOST has no generated data or tandem_fwref (build the host tree first)"; exit 1; }

GEN=""
command -v ninja >/dev/null 2>&1 && GEN="-G Ninja"
cross_build() {  # dir target [cmake args]
  local dir=$1 target=$2; shift 2
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S "$SRC/firmware" -B "$dir" $GEN --toolchain "$SRC/cmake/arm-none-eabi.cmake" -DTANDEM_WERROR=ON \
      -DTANDEM_FW_DATA_DIR="$HOST" "$@" > "$dir.configure.log" 2>&1 || { cat "$dir.configure.log"; exit 1; }
  fi
  cmake --build "$dir" -j "$JOBS" $target > "$dir.build.log" 2>&1 || { cat "$dir.build.log"; exit 1; }
}
run_qemu() {  # elf out
  timeout 120 qemu-system-arm -M netduinoplus2 -nographic -monitor none -semihosting-config enable=on,target=native \
    -icount shift=$SHIFT,align=off -kernel "$1" > "$2" 2>&1 < /dev/null || { echo "FAIL: qemu exit status $? for $1"; cat "$2" | tail -5; exit 1; }
}

t0=$(date +%s)
ARM=$BIN/firmware-arm
ARM_EXACT=$BIN/firmware-arm-exact
mkdir -p "$ARM" "$ARM_EXACT"
cross_build "$ARM" "" -DCMAKE_BUILD_TYPE=MinSizeRel    # every image: sizes
cross_build "$ARM_EXACT" "--target tandem_fw" -DCMAKE_BUILD_TYPE=Release -DTANDEM_FW_FP_CONTRACT=off
run_qemu "$ARM/tandem_fw.elf" "$ARM/tandem_fw.out"
run_qemu "$ARM_EXACT/tandem_fw.elf" "$ARM_EXACT/tandem_fw.out"

status=0
echo "== firmware ($(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$ARM/CMakeCache.txt"), -ffp-contract=fast) vs host float"
"$HOST/tandem_fwref" --root "$SRC" --compare "$ARM/tandem_fw.out" --tol 1e-5 --icount-shift $SHIFT || status=1
echo "== firmware (Release -O3, -ffp-contract=off) vs host float: must be bit-identical"
"$HOST/tandem_fwref" --root "$SRC" --compare "$ARM_EXACT/tandem_fw.out" --tol 0 --icount-shift $SHIFT \
  > "$ARM_EXACT/compare.txt" || status=1
grep -E 'firmware \(|instructions per step|budget|FIRMWARE|FAIL' "$ARM_EXACT/compare.txt" || true

# Sizes: flash = everything loaded into flash (vectors, code, constants, .data's initial values);
# RAM = .data + .bss (static; the stack comes on top, see "peak stack" above).
sizes() {
  arm-none-eabi-size -A "$1" | awk '
    $1 ~ /^\.(isr_vector|text|rodata|ARM\.extab|ARM\.exidx|preinit_array|init_array|fini_array)$/ { flash += $2 }
    $1 == ".data" { flash += $2; ram += $2 }
    $1 == ".bss" { ram += $2 }
    END { print flash, ram }'
}
read -r base_flash base_ram < <(sizes "$ARM/tandem_fw_none.elf")
echo "== sizes, $(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$ARM/CMakeCache.txt") (arm-none-eabi-size; image minus the image without controllers = the controller's cost)"
berkeley() { arm-none-eabi-size -B "$1" | awk 'NR == 2 { printf "text %d data %d bss %d", $1, $2, $3 }'; }
printf '  %-58s %8s %8s\n' "image" "flash B" "RAM B"
printf '  %-58s %8d %8d   [%s]\n' "tandem_fw_none (harness + input stream)" "$base_flash" "$base_ram" "$(berkeley "$ARM/tandem_fw_none.elf")"
for elf in "$ARM"/tandem_fw_*.elf; do
  name=$(basename "$elf" .elf)
  [ "$name" = tandem_fw_none ] && continue
  read -r f r < <(sizes "$elf")
  printf '  %-58s %8d %8d   controller: +%d B flash (%.1f KiB), +%d B RAM   [%s]\n' "$name" "$f" "$r" $((f - base_flash)) \
    "$(awk -v x=$((f - base_flash)) 'BEGIN{print x/1024}')" $((r - base_ram)) "$(berkeley "$elf")"
done
# The core's own objects in an image (map file): code + constants + data per object of libtandem_core.a.
core_share() {
  awk '
  function hex(h,   i, c, v) { v = 0; h = tolower(substr(h, 3)); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); v = v * 16 + c - 1 }; return v }
  /^Linker script and memory map/ { inmap = 1 }
  !inmap { next }
  /^ \.[A-Za-z_.]+/ && NF == 1 { pending = 1; next }
  {
    if (pending && NF == 3 && $1 ~ /^0x/) { size = $2; obj = $3 }
    else if (NF == 4 && $1 ~ /^\./ && $2 ~ /^0x/) { size = $3; obj = $4 }
    else { pending = 0; next }
    pending = 0
    if (obj ~ /libtandem_core\.a/) { sub(/.*\(/, "", obj); sub(/\)/, "", obj); sum[obj] += hex(size); total += hex(size) }
  }
  END { printf "%d B (", total; for (o in sum) printf "%s %d; ", o, sum[o]; printf ")" }' "$1" 2>/dev/null || echo "n/a"
}
echo "== core's share (map file: input sections of libtandem_core.a kept in the image, bytes)"
for elf in "$ARM"/tandem_fw_*.elf; do
  name=$(basename "$elf" .elf)
  [ "$name" = tandem_fw_none ] && continue
  echo "  $name: $(core_share "$ARM/$name.map")"
done
echo "firmware test: $(( $(date +%s) - t0 )) s"
exit $status
