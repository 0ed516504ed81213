# SPDX-License-Identifier: Apache-2.0
# tools/vm/common.sh — shared settings of the VM scripts (sourced, not run).
#
# UPRIGHT_VM_CACHE  cache of downloaded/extracted Debian packages, the built
#                   gpio-sim.ko and vmlinux (default ${XDG_CACHE_HOME:-$HOME/.cache}/upright-vm)
# UPRIGHT_VM_ABI    kernel ABI to use, e.g. 6.1.0-58 (default: the one the
#                   archive's linux-image-amd64 currently depends on)

VM_CACHE="${UPRIGHT_VM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/upright-vm}"
VM_SRC_SERIES=6.1   # linux-source-6.1: the series Debian 12 ships

vm_log() { echo "upright-vm: $*" >&2; }
vm_die() { echo "upright-vm: error: $*" >&2; exit 1; }

vm_abi_apt() {
    apt-cache depends linux-image-amd64 2>/dev/null |
        sed -n "s/.*Depends: linux-image-\(${VM_SRC_SERIES//./\\.}\.0-[0-9]*\)-amd64\$/\1/p" | head -n1
}

# The current ABI (e.g. 6.1.0-58): what linux-image-amd64 depends on, found
# with apt-cache, never pinned. Falls back to the newest ABI already cached
# when apt-cache knows no candidate (offline machine with a warm cache).
vm_abi() {
    if [ -n "${UPRIGHT_VM_ABI:-}" ]; then echo "$UPRIGHT_VM_ABI"; return; fi
    local abi memo="$VM_CACHE/current-abi"
    # apt-cache takes ~0.5 s: its answer is remembered for 60 minutes.
    if [ -f "$memo" ] && [ -n "$(find "$memo" -mmin -60 2>/dev/null)" ]; then
        abi=$(cat "$memo")
        [ -n "$abi" ] && { echo "$abi"; return; }
    fi
    abi=$(vm_abi_apt)
    if [ -z "$abi" ] && [ ! -d "$VM_CACHE" ] && [ "$(id -u)" -eq 0 ]; then
        vm_log "apt knows no linux-image-amd64: running apt-get update"
        apt-get update -q >&2 || true
        abi=$(vm_abi_apt)
    fi
    if [ -z "$abi" ]; then
        abi=$(ls -1 "$VM_CACHE" 2>/dev/null | grep -E "^${VM_SRC_SERIES//./\\.}\.0-[0-9]+\$" | sort -V | tail -n1)
    fi
    [ -n "$abi" ] && mkdir -p "$VM_CACHE" && echo "$abi" > "$memo.tmp" && mv "$memo.tmp" "$memo"
    [ -n "$abi" ] || vm_die "cannot find the kernel ABI: apt-cache depends linux-image-amd64 gave no linux-image-${VM_SRC_SERIES}.0-N-amd64 (run apt-get update)"
    echo "$abi"
}
