#!/usr/bin/env bash
# Installs, idempotently, the Debian 12 packages vplab needs: the Vulkan
# loader and headers, Mesa's lavapipe (a CPU Vulkan driver), the Khronos
# validation layer, the static glslang/shaderc libraries build.rs links, and
# the font the bench's charts embed. With --test, also what the tests use:
# Xvfb (the viewer's window) with the X libraries winit loads, and
# RenderDoc's library and command-line tool (captures, and their XML), and
# python3 (tools/gpu-check writes its report with it; a test runs it).
# Does nothing (and prints nothing) when all of them are installed.
set -euo pipefail

packages=(
  libvulkan1 libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  glslang-dev libshaderc-dev spirv-tools fonts-dejavu-core
)
if [ "${1:-}" = "--test" ]; then
  packages+=(
    xvfb xauth libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon-x11-0
    renderdoccmd librenderdoc librenderdoc-dev python3
  )
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

command -v apt-get >/dev/null || {
  echo "tools/setup.sh: missing ${missing[*]}, and this is not a Debian system: install their equivalents" >&2
  exit 1
}
SUDO=
[ "$(id -u)" -eq 0 ] || SUDO=sudo
echo "tools/setup.sh: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
