#!/usr/bin/env bash
# The tools of `make firmware-check`, from Debian/Ubuntu packages, installed only when missing:
# gcc and clang (host builds), gcc-arm-none-eabi with newlib (the Cortex-M7 cross build, libm),
# qemu-system-arm (the emulated mps2-an500 board). Needs root or password-less sudo.
set -euo pipefail
declare -A package=(
    [gcc]=gcc [clang]=clang [make]=make [arm-none-eabi-gcc]=gcc-arm-none-eabi
    [qemu-system-arm]=qemu-system-arm
)
missing=()
for tool in "${!package[@]}"; do
    command -v "$tool" >/dev/null || missing+=("${package[$tool]}")
done
# newlib's C library and libm for the hard-float Cortex-M7 multilib
if command -v arm-none-eabi-gcc >/dev/null; then
    libm=$(arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb \
        -print-file-name=libm.a)
    [ -f "$libm" ] || missing+=(libnewlib-arm-none-eabi)
else
    missing+=(libnewlib-arm-none-eabi)
fi
[ ${#missing[@]} -eq 0 ] && exit 0
sudo=""
if [ "$(id -u)" -ne 0 ]; then
    if sudo -n true 2>/dev/null; then sudo="sudo -n"; else
        echo "firmware-check needs: ${missing[*]} (apt-get install them as root)" >&2
        exit 2
    fi
fi
echo "installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
