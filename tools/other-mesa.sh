#!/usr/bin/env bash
# Run a command on Debian's newer Mesa without installing it over the system's: bookworm's
# backports carry Mesa 25 built for bookworm (on its LLVM 15). Its packages are unpacked once into
# out/mesa/<suite>/, and the command runs with their library folder first on LD_LIBRARY_PATH,
# where glvnd's libEGL finds the vendor library libEGL_mesa.so.0 by name.
#   bash tools/other-mesa.sh .venv/bin/playground check-all
#   bash tools/other-mesa.sh .venv/bin/python -m pytest -q
# The grader's sandboxed children get no LD_LIBRARY_PATH (bubblewrap's allow-list of variables),
# so they stay on the system's Mesa; the checks, renders and references run on this one.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || { echo "usage: bash tools/other-mesa.sh COMMAND [ARGS...]" >&2; exit 2; }
suite="${MESA_SUITE:-bookworm-backports}"
dest="$PWD/out/mesa/$suite"
if [ ! -f "$dest/unpacked" ]; then
    command -v apt-get >/dev/null && command -v dpkg-deb >/dev/null || {
        echo "other-mesa: needs apt-get and dpkg-deb (a Debian machine)" >&2; exit 2; }
    . /etc/os-release
    [ "${VERSION_CODENAME:-}" = bookworm ] || echo "other-mesa: this machine is" \
        "${VERSION_CODENAME:-not Debian}, the packages are built for bookworm" >&2
    apt="$dest/apt"
    rm -rf "$dest" && mkdir -p "$apt/lists/partial" "$apt/cache/archives/partial" "$apt/debs"
    echo "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg]" \
        "http://deb.debian.org/debian $suite main" > "$apt/sources.list"
    opts=(-o Dir::Etc::sourcelist="$apt/sources.list" -o Dir::Etc::sourceparts=/dev/null
          -o Dir::State::Lists="$apt/lists" -o Dir::Cache="$apt/cache" -o Debug::NoLocking=1
          -o APT::Sandbox::User="$(id -un)")
    apt-get "${opts[@]}" update -qq
    # what Mesa 25.0.7 needs beyond bookworm's own libraries (apt-get -s install from the suite
    # lists it); a later Mesa in the suite may need more, and then fails to load
    pkgs="mesa-libgallium libegl-mesa0 libgbm1 libgl1-mesa-dri libglx-mesa0 libdrm2
          libdrm-amdgpu1 libdrm-intel1 libdrm-nouveau2 libdrm-radeon1"
    (cd "$apt/debs" && apt-get -qq "${opts[@]}" download $(printf "%s/$suite " $pkgs))
    for f in "$apt"/debs/*.deb; do dpkg-deb -x "$f" "$dest/root"; done
    touch "$dest/unpacked"
fi
egl=$(find "$dest/root" -name libEGL_mesa.so.0 | head -n 1)
[ -n "$egl" ] || { echo "other-mesa: no libEGL_mesa.so.0 in $dest; remove it and retry" >&2; exit 1; }
echo "other-mesa: $(basename "$(ls "$dest"/apt/debs/libegl-mesa0_*.deb)" .deb)" >&2
export LD_LIBRARY_PATH="$(dirname "$egl")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
exec "$@"
