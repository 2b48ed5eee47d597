#!/usr/bin/env bash
# Installs the Debian packages the build needs, if they are missing:
#   libsundials-dev  SUNDIALS 6.4.1 headers and shared libraries (CVODE, ARKODE), linked dynamically
#   libclang-dev     libclang, which bindgen uses to read the SUNDIALS headers
# Needs root or sudo; otherwise it prints the command to run and exits 2.
set -euo pipefail
packages=(libsundials-dev libclang-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "space-elevator: installing Debian packages: ${missing[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "space-elevator: please install them as root:  apt-get install ${missing[*]}" >&2
  exit 2
fi
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
