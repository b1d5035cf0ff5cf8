# Shared by the tools/ scripts: logging, root commands, and the Debian packages the project needs.

log() { printf '\033[1m==> %s\033[0m\n' "$*" >&2; }
die() { printf 'error: %s\n' "$*" >&2; exit 1; }

# Runs a command as root: directly when root, through sudo otherwise.
as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else die "need root for: $* (run as root or install sudo)"
  fi
}

apt_updated=0
apt_update_once() {
  if [ "$apt_updated" -eq 0 ]; then
    log "apt-get update"
    as_root apt-get update -q || die "apt-get update failed"
    apt_updated=1
  fi
}

# Everything the build, the tests and the tools use, by Debian 12 package name.
ARAP_PACKAGES=(
  g++ cmake ninja-build git pkg-config ca-certificates
  libeigen3-dev libmetis-dev libtinyobjloader-dev libfmt-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools libglm-dev libglfw3-dev libstb-dev libimgui-dev
  xvfb xauth
)

# Installs the packages of the list that are missing; prints what it does.
install_missing() {
  local missing=()
  for pkg in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
      missing+=("$pkg")
    fi
  done
  if [ "${#missing[@]}" -eq 0 ]; then
    log "all ${#} Debian packages are installed"
    return 0
  fi
  log "installing missing packages: ${missing[*]}"
  apt_update_once
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" \
    || die "apt-get install failed for: ${missing[*]}"
}
