#!/usr/bin/env bash
# Installs, idempotently, the system packages vplab needs on Debian 12:
# the Vulkan loader and headers, Mesa's lavapipe (a CPU Vulkan driver), the
# Khronos validation layer, and the glslang/shaderc libraries build.rs links.
# Prints nothing and does nothing when everything is already there.
set -euo pipefail

packages=(
  libvulkan1 libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  glslang-dev libshaderc-dev spirv-tools
  xvfb
)
# Optional extras used by some tests when present (RenderDoc capture checks).
optional=(renderdoc librenderdoc-dev vulkan-tools)

missing=()
for p in "${packages[@]}" "${optional[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
echo "tools/setup.sh: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# Required packages first: fail loudly if one cannot be had.
req=()
for p in "${missing[@]}"; do
  for q in "${packages[@]}"; do [ "$p" = "$q" ] && req+=("$p"); done
done
if [ ${#req[@]} -gt 0 ]; then
  $SUDO apt-get install -y -qq --no-install-recommends "${req[@]}" >/dev/null
fi
# Optional packages: best effort, one at a time.
for p in "${missing[@]}"; do
  for q in "${optional[@]}"; do
    if [ "$p" = "$q" ]; then
      $SUDO apt-get install -y -qq --no-install-recommends "$p" >/dev/null 2>&1 ||
        echo "tools/setup.sh: optional package $p not installed" >&2
    fi
  done
done
