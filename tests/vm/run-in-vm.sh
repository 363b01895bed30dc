#!/bin/bash
# run-in-vm.sh - run a shell script as root inside a throw-away Linux VM that
# has SocketCAN and an up vcan0 interface (and the SLCAN line discipline,
# slcand, and optional extra serial ports to run it on).
#
# The host kernel has no CAN support, so this boots Debian's stock kernel
# (linux-image-amd64) under qemu-system-x86_64 (software emulation, no KVM)
# with a small busybox initramfs. See tests/vm/README.md.
#
# Usage: run-in-vm.sh [options] SCRIPT
#   SCRIPT             /bin/sh script run by busybox sh in the VM ("-": stdin)
#   --bin FILE         copy FILE into /bin of the VM (repeatable; shared
#                      libraries of dynamic executables are copied too)
#   --file SRC:DEST    copy SRC (file or directory) to DEST in the VM
#                      (repeatable; DEST ending in "/" keeps SRC's name)
#   --cache DIR        cache directory (default: <repo>/build/vm)
#   --serial BACKEND   one more serial port in the VM, wired to a qemu
#                      chardev BACKEND (repeatable, at most 4), e.g.
#                      socket,host=127.0.0.1,port=7010 (a TCP client) or
#                      serial,path=/dev/pts/5 (a host tty); the first is
#                      /dev/ttyS3, the next /dev/ttyS4.. (PCI 16550s)
#   --timeout S        kill the VM after S seconds (default: 120)
#   --prepare          only fill the cache (kernel, base initramfs); no boot
#   --verbose          show the kernel console log after the run
#
# The script's stdout and stderr are passed through; the exit status of
# run-in-vm.sh is the script's exit status. Harness failures exit with 125
# (124 if the VM timed out), always with a "run-in-vm: error:" message.

set -euo pipefail

SELF_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_ROOT=$(cd "$SELF_DIR/../.." && pwd)
INIT_SRC=$SELF_DIR/vm-init.sh

# Kernel modules wanted in the VM; their dependencies are added
# automatically (from each module's "depends=" field) and loaded first.
# slcan: the SLCAN line discipline (N_SLCAN), for slcand on a serial port.
WANT_MODULES="vcan can-raw slcan"
# can-utils programs copied into the VM.
CAN_UTILS="cansend candump cangen slcand"
BUSYBOX=/bin/busybox

die() {
	echo "run-in-vm: error: $*" >&2
	exit 125
}
note() { echo "run-in-vm: $*" >&2; }

usage() {
	sed -n '/^# Usage:/,/^# (124/s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"
}

# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------
CACHE=$REPO_ROOT/build/vm
TIMEOUT=120
PREPARE_ONLY=0
VERBOSE=0
BINS=()
FILES=()
SERIALS=()
SCRIPT=

while [ $# -gt 0 ]; do
	case $1 in
	--cache) [ $# -ge 2 ] || die "--cache needs a directory"; CACHE=$2; shift 2 ;;
	--bin) [ $# -ge 2 ] || die "--bin needs a file"; BINS+=("$2"); shift 2 ;;
	--file) [ $# -ge 2 ] || die "--file needs SRC:DEST"; FILES+=("$2"); shift 2 ;;
	--timeout) [ $# -ge 2 ] || die "--timeout needs seconds"; TIMEOUT=$2; shift 2 ;;
	--serial) [ $# -ge 2 ] || die "--serial needs a chardev backend"; SERIALS+=("$2"); shift 2 ;;
	--prepare) PREPARE_ONLY=1; shift ;;
	--verbose) VERBOSE=1; shift ;;
	-h | --help) usage; exit 0 ;;
	--) shift; break ;;
	-?*) die "unknown option '$1' (see --help)" ;;
	*) break ;;
	esac
done
if [ "$PREPARE_ONLY" = 0 ]; then
	[ $# -eq 1 ] || { usage >&2; die "expected exactly one SCRIPT argument"; }
	SCRIPT=$1
	if [ "$SCRIPT" != - ] && [ ! -f "$SCRIPT" ]; then
		die "script '$SCRIPT' not found"
	fi
fi
case $TIMEOUT in '' | *[!0-9]*) die "--timeout wants whole seconds, got '$TIMEOUT'" ;; esac
for b in ${BINS[@]+"${BINS[@]}"}; do
	[ -f "$b" ] || die "--bin '$b': no such file"
done
[ "${#SERIALS[@]}" -le 4 ] || die "--serial: at most 4 extra serial ports (got ${#SERIALS[@]})"
for c in ${SERIALS[@]+"${SERIALS[@]}"}; do
	case $c in
	*id=* | *,mux=*) die "--serial '$c': give the backend only (run-in-vm.sh sets the id)" ;;
	[a-z]*) ;;
	*) die "--serial '$c': expected a qemu chardev backend, e.g. socket,host=127.0.0.1,port=7010" ;;
	esac
done
for f in ${FILES[@]+"${FILES[@]}"}; do
	case $f in
	?*:/?*) [ -e "${f%%:*}" ] || die "--file '$f': '${f%%:*}' does not exist" ;;
	*) die "--file '$f': expected SRC:DEST with an absolute DEST" ;;
	esac
done

# ---------------------------------------------------------------------------
# Host tools; each missing one names the Debian package that provides it.
# ---------------------------------------------------------------------------
need() { # need COMMAND PACKAGE
	command -v "$1" >/dev/null 2>&1 ||
		die "'$1' not found: install the Debian package '$2' (apt-get install $2)"
}
need qemu-system-x86_64 qemu-system-x86
need timeout coreutils
need sha256sum coreutils
need gzip gzip
need ldd libc-bin
need apt-cache apt
need apt-get apt
need dpkg-deb dpkg
need flock util-linux
for u in $CAN_UTILS; do need "$u" can-utils; done
[ -x "$BUSYBOX" ] ||
	die "$BUSYBOX not found: install the Debian package 'busybox-static'"
# The dynamic 'busybox' package also installs /bin/busybox; it would not run
# in the VM without its libraries.
if ldd "$BUSYBOX" >/dev/null 2>&1; then
	die "$BUSYBOX is dynamically linked: install 'busybox-static' instead of 'busybox'"
fi

mkdir -p "$CACHE" || die "cannot create cache directory '$CACHE'"
CACHE=$(cd "$CACHE" && pwd)

TMP=$(mktemp -d "${TMPDIR:-/tmp}/run-in-vm.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------

# copy_libs ROOT FILE: copy the shared libraries and dynamic loader FILE
# needs (as listed by ldd) to the same paths under ROOT. Static executables
# and non-ELF files (scripts) need nothing.
copy_libs() {
	local root=$1 file=$2 out line lib
	out=$(ldd "$file" 2>/dev/null) || return 0
	while IFS= read -r line; do
		case $line in
		*"=> not found"*) die "'$file' needs ${line%% *}, which ldd cannot find" ;;
		*"=> /"*) lib=${line#*=> }; lib=${lib%% (*} ;;
		*/*) lib=${line#"${line%%[! 	]*}"}; lib=${lib%% (*} ;; # loader
		*) continue ;; # linux-vdso.so.1 and the like
		esac
		if [ ! -e "$root$lib" ]; then
			mkdir -p "$root$(dirname "$lib")"
			cp -L "$lib" "$root$lib"
		fi
	done <<<"$out"
}

# mkcpio DIR OUT: pack DIR as a gzip'd cpio (newc) archive owned by root.
# busybox's cpio is used, so the 'cpio' package is not needed.
mkcpio() {
	(cd "$1" && find . -mindepth 1 | LC_ALL=C sort |
		"$BUSYBOX" cpio -o -H newc -R 0:0 2>/dev/null) | gzip -1 >"$2" ||
		die "packing $1 into $2 failed"
}

# decompress_ko SRC DEST: copy a kernel module, decompressing .ko.xz/.zst/.gz
# (busybox insmod only reads plain .ko files).
decompress_ko() {
	case $1 in
	*.ko.xz) need xz xz-utils; xz -dc "$1" >"$2" ;;
	*.ko.zst) need zstd zstd; zstd -qdc "$1" >"$2" ;;
	*.ko.gz) gzip -dc "$1" >"$2" ;;
	*.ko) cp "$1" "$2" ;;
	*) die "unexpected module file '$1'" ;;
	esac
}

# ---------------------------------------------------------------------------
# 1. Kernel and modules from Debian's linux-image-amd64
# ---------------------------------------------------------------------------

# Resolve the metapackage to the real package and its version, e.g.
# "linux-image-6.1.0-58-amd64 6.1.194-1". Prints nothing if apt has no
# metadata (e.g. 'apt-get update' was never run).
resolve_kernel_pkg() {
	local dep pkg ver
	dep=$(apt-cache show --no-all-versions linux-image-amd64 2>/dev/null |
		sed -n 's/^Depends: //p' | head -n 1) || return 0
	# e.g. "linux-image-6.1.0-58-amd64 (= 6.1.194-1)"
	dep=$(printf '%s\n' "$dep" | tr ',' '\n' | grep -m 1 '^ *linux-image-[0-9][^ ]*-amd64') ||
		return 0
	pkg=$(printf '%s\n' "$dep" | sed 's/^ *\([^ ]*\).*/\1/')
	ver=$(printf '%s\n' "$dep" | sed -n 's/.*(= *\([^ )]*\)).*/\1/p')
	if [ -z "$ver" ]; then
		ver=$(apt-cache show --no-all-versions "$pkg" 2>/dev/null |
			sed -n 's/^Version: //p' | head -n 1) || return 0
	fi
	if [ -n "$ver" ]; then echo "$pkg $ver"; fi
}

# Same, but memoised in the cache: apt-cache takes ~0.6 s per call here (no
# pkgcache.bin), so the answer is reused while the apt lists are unchanged.
resolve_kernel_pkg_cached() {
	local sig memo=$CACHE/kernel.resolved
	sig=$({ stat -c "%n %s %Y" /var/lib/apt/lists/*Packages* \
		/etc/apt/sources.list /etc/apt/sources.list.d/* 2>/dev/null || true; } | sha256sum)
	if [ -f "$memo" ] && [ "$(head -n 1 "$memo")" = "$sig" ]; then
		sed -n 2p "$memo"
		return 0
	fi
	local res
	res=$(resolve_kernel_pkg)
	if [ -n "$res" ]; then printf "%s\n%s\n" "$sig" "$res" >"$memo"; fi
	printf '%s\n' "$res"
}

# fetch_kernel DIR PKG VER: download PKG=VER and put into DIR:
#   vmlinuz, modules/NAME.ko (uncompressed), modules.order (load order),
#   modules.want (the WANT_MODULES this was made for), kernel.id
fetch_kernel() {
	local dir=$1 pkg=$2 ver=$3 work deb tree kver
	work=$TMP/kernel
	mkdir -p "$work/deb" "$work/out/modules"
	note "downloading $pkg ($ver) with apt-get download ..."
	# apt may warn about its sandbox user when run as root; only show its
	# output if it fails.
	if ! (cd "$work/deb" && apt-get download "$pkg=$ver") >"$work/apt.log" 2>&1; then
		cat "$work/apt.log" >&2
		die "apt-get download $pkg=$ver failed (are Debian's apt sources reachable?)"
	fi
	local debs=("$work/deb"/*.deb)
	deb=${debs[0]}
	[ -f "$deb" ] || die "apt-get download $pkg=$ver produced no .deb"
	note "extracting $(basename "$deb") ..."
	dpkg-deb -x "$deb" "$work/x" || die "dpkg-deb -x $deb failed"
	rm -f "$deb"

	local vmlinuzes=("$work/x/boot"/vmlinuz-*) vmlinuz
	vmlinuz=${vmlinuzes[0]}
	[ -f "$vmlinuz" ] || die "$pkg contains no boot/vmlinuz-*"
	cp "$vmlinuz" "$work/out/vmlinuz"
	kver=${vmlinuz##*/vmlinuz-}
	tree=$work/x/lib/modules/$kver
	[ -d "$tree/kernel" ] || die "$pkg contains no lib/modules/$kver/kernel"

	# Index modules by canonical name ('-' and '_' are equivalent).
	local -A path_of=() done_=()
	local f n order=()
	while IFS= read -r f; do
		n=${f##*/}; n=${n%%.ko*}; n=${n//-/_}
		path_of[$n]=$f
	done < <(find "$tree/kernel" -name '*.ko' -o -name '*.ko.*')

	# Depth-first walk: dependencies go before the module needing them.
	add_module() {
		local name=${1//-/_} deps d tmpko
		[ -z "${done_[$name]+x}" ] || return 0
		done_[$name]=1
		if [ -z "${path_of[$name]+x}" ]; then
			# Built into the kernel: nothing to load.
			if grep -q "/${name}.ko\$\|/${name//_/-}.ko\$" "$tree/modules.builtin" 2>/dev/null; then
				return 0
			fi
			die "kernel module '$1' not found in $pkg"
		fi
		tmpko=$work/out/modules/$name.ko
		decompress_ko "${path_of[$name]}" "$tmpko"
		deps=$(tr '\0' '\n' <"$tmpko" | sed -n 's/^depends=//p')
		deps=${deps%%$'\n'*}
		for d in ${deps//,/ }; do add_module "$d"; done
		order+=("$name")
	}
	local m
	for m in $WANT_MODULES; do add_module "$m"; done
	printf '%s\n' "${order[@]}" >"$work/out/modules.order"
	echo "$WANT_MODULES" >"$work/out/modules.want"
	echo "$pkg $ver $kver" >"$work/out/kernel.id"
	rm -rf "$work/x"

	rm -rf "$dir"
	mkdir -p "$(dirname "$dir")"
	mv "$work/out" "$dir"
	# Drop kernels of older package versions.
	find "$(dirname "$dir")" -mindepth 1 -maxdepth 1 ! -name "$(basename "$dir")" -exec rm -rf {} +
	note "kernel $kver ready; module load order: ${order[*]}"
}

prepare_kernel() {
	local res pkg ver dir
	res=$(resolve_kernel_pkg_cached)
	if [ -z "$res" ]; then
		# No apt metadata: reuse the cached kernel if there is one.
		local cached=("$CACHE"/kernel/*/kernel.id)
		if [ -f "${cached[0]}" ]; then
			KDIR=${cached[0]%/kernel.id}
			note "apt has no data on linux-image-amd64; using cached $(cut -d' ' -f1,2 "$KDIR/kernel.id")"
			return 0
		fi
		die "cannot resolve Debian package 'linux-image-amd64' with apt-cache: run 'apt-get update' (needs Debian's main archive in the apt sources)"
	fi
	pkg=${res% *}; ver=${res#* }
	KDIR=$CACHE/kernel/${pkg}_$ver
	if [ -f "$KDIR/kernel.id" ] && [ "$(cat "$KDIR/modules.want")" = "$WANT_MODULES" ]; then
		return 0
	fi
	fetch_kernel "$KDIR" "$pkg" "$ver"
}

# ---------------------------------------------------------------------------
# 2. Base initramfs (busybox, modules, can-utils, init), cached by content
# ---------------------------------------------------------------------------
prepare_base() {
	local key stage u p
	# Everything that goes into the base image determines its key.
	key=$({
		cat "$KDIR/kernel.id" "$KDIR/modules.order"
		for u in $CAN_UTILS; do
			p=$(command -v "$u"); echo "$p"; ldd "$p" 2>/dev/null | sed 's/ (0x.*//'
		done
		# Contents only (no paths), so the key does not depend on how the
		# script was invoked or where the cache is.
		for p in "${BASH_SOURCE[0]}" "$INIT_SRC" "$BUSYBOX" "$KDIR"/modules/*.ko; do
			sha256sum <"$p"
		done
		for u in $CAN_UTILS; do sha256sum <"$(command -v "$u")"; done
	} | sha256sum | cut -c1-16)
	BASE=$CACHE/initramfs-base-$key.cpio.gz
	[ -f "$BASE" ] && return 0

	note "building base initramfs ..."
	stage=$TMP/base
	mkdir -p "$stage"/{bin,dev,proc,sys,tmp,etc,vm,lib/modules,usr,root}
	ln -s bin "$stage/sbin"
	ln -s ../bin "$stage/usr/bin"
	ln -s ../bin "$stage/usr/sbin"
	cp "$BUSYBOX" "$stage/bin/busybox"
	local applet
	for applet in $("$BUSYBOX" --list); do
		[ -e "$stage/bin/$applet" ] || ln -s busybox "$stage/bin/$applet"
	done
	for u in $CAN_UTILS; do
		p=$(command -v "$u")
		cp -L "$p" "$stage/bin/$u"
		copy_libs "$stage" "$p"
	done
	cp "$KDIR"/modules/*.ko "$stage/lib/modules/"
	cp "$KDIR/modules.order" "$stage/etc/vm-modules"
	cp "$INIT_SRC" "$stage/init"
	chmod 755 "$stage/init"
	mkcpio "$stage" "$TMP/base.cpio.gz"
	# Keep only the current base image.
	rm -f "$CACHE"/initramfs-base-*.cpio.gz
	mv "$TMP/base.cpio.gz" "$BASE"
}

# Cache preparation is serialised, so parallel runs (make -j) are safe.
exec 9>"$CACHE/.lock"
flock 9
prepare_kernel
prepare_base
flock -u 9
exec 9>&-

if [ "$PREPARE_ONLY" = 1 ]; then
	note "cache ready in $CACHE"
	exit 0
fi

# ---------------------------------------------------------------------------
# 3. Per-run overlay (script, --bin, --file), appended to the base image.
#    The kernel unpacks concatenated gzip'd cpio archives in order.
# ---------------------------------------------------------------------------
ov=$TMP/overlay
mkdir -p "$ov/vm" "$ov/bin"
if [ "$SCRIPT" = - ]; then
	cat >"$ov/vm/script.sh"
else
	cp "$SCRIPT" "$ov/vm/script.sh"
fi
for b in ${BINS[@]+"${BINS[@]}"}; do
	cp -L "$b" "$ov/bin/$(basename "$b")"
	chmod 755 "$ov/bin/$(basename "$b")"
	copy_libs "$ov" "$b"
done
for f in ${FILES[@]+"${FILES[@]}"}; do
	src=${f%%:*}; dest=${f#*:}
	case $dest in */) dest=$dest$(basename "$src") ;; esac
	mkdir -p "$ov$(dirname "$dest")"
	cp -a "$src" "$ov$dest"
done
# The VM's speed: vm-init.sh times the same busybox loop before the script
# and exports VM_SLOWDOWN (how many times slower than this host, >= 1), so
# the scripts scale their waits by it (under TCG on a loaded machine the
# VM runs 10-50x slower than the host). The host's time: the best of three.
host_ms=""
for _ in 1 2 3; do
	t0=$(date +%s%N)
	"$BUSYBOX" sh -c "$(sed -n 's/^CALIB_LOOP=//p' "$INIT_SRC" | tr -d "'")"
	ms=$((($(date +%s%N) - t0) / 1000000))
	[ "$ms" -ge 1 ] || ms=1
	if [ -z "$host_ms" ] || [ "$ms" -lt "$host_ms" ]; then host_ms=$ms; fi
done
echo "$host_ms" >"$ov/vm/host-calib-ms"
mkcpio "$ov" "$TMP/overlay.cpio.gz"
cat "$BASE" "$TMP/overlay.cpio.gz" >"$TMP/initrd.img"

# ---------------------------------------------------------------------------
# 4. Boot. ttyS0 = kernel console -> log file, ttyS1 = script stdout ->
#    our stdout, ttyS2 = script stderr -> our stderr (see vm-init.sh).
#    stderr goes through a FIFO and cat: a chardev that reopened
#    /dev/stderr would get its own file offset and overwrite output when
#    stderr is a file (e.g. "run-in-vm.sh ... >log 2>&1").
# ---------------------------------------------------------------------------
LOG=$TMP/console.log
# Use KVM when the host has it (much faster); software emulation otherwise.
ACCEL=(-accel tcg)
if [ -w /dev/kvm ]; then ACCEL=(-accel kvm -cpu host -accel tcg); fi
ERR_FIFO=$TMP/stderr.fifo
mkfifo "$ERR_FIFO"
cat "$ERR_FIFO" >&2 &
cat_pid=$!

# Extra serial ports (--serial): the first is the fourth ISA UART (ttyS3,
# the last the pc machine has); the others are PCI 16550s (pci-serial),
# which the kernel's built-in 8250_pci numbers ttyS4.. once 8250.nr_uarts
# leaves room (Debian's kernel registers 4 by default).
EXTRA=()
for i in ${SERIALS[@]+"${!SERIALS[@]}"}; do
	EXTRA+=(-chardev "${SERIALS[$i]},id=ext$i")
	if [ "$i" = 0 ]; then
		EXTRA+=(-serial chardev:ext0)
	else
		EXTRA+=(-device "pci-serial,chardev=ext$i")
	fi
done

set +e
timeout --foreground -k 5 "$TIMEOUT" qemu-system-x86_64 \
	-m 512 -smp 1 -nographic -no-reboot -nic none -monitor none \
	"${ACCEL[@]}" \
	-device isa-debug-exit,iobase=0xf4,iosize=0x04 \
	-kernel "$KDIR/vmlinuz" -initrd "$TMP/initrd.img" \
	-chardev file,id=con,path="$LOG" -serial chardev:con \
	-chardev stdio,id=out,signal=off -serial chardev:out \
	-chardev file,id=err,path="$ERR_FIFO" -serial chardev:err \
	${EXTRA[@]+"${EXTRA[@]}"} \
	-append "console=ttyS0 quiet loglevel=3 panic=-1 oops=panic 8250.nr_uarts=8" \
	</dev/null
st=$?
# If qemu died before opening the FIFO, cat still waits in open(): open it
# read-write (never blocks) and close it again, so that cat sees EOF.
exec 8<>"$ERR_FIFO"
exec 8>&-
wait "$cat_pid"
set -e

# Keep the last console log in the cache for post-mortems.
cp "$LOG" "$CACHE/last-console.log" 2>/dev/null || true
# The console log without \r and the terminal escapes SeaBIOS prints.
clean_log() {
	tr -d "\r" <"$LOG" | sed "s/\x1b\[[?0-9;]*[a-zA-Z]//g; s/\x1bc//g"
}
if [ "$VERBOSE" = 1 ]; then
	echo "----- kernel console (ttyS0) -----" >&2
	clean_log >&2
fi
show_log() {
	echo "----- last lines of the kernel console ($CACHE/last-console.log) -----" >&2
	clean_log | tail -n 30 >&2
}

# What init reported on the console (full 0..255 range).
reported=$(clean_log | sed -n 's/^.*run-in-vm: exit-status=\([0-9]*\)$/\1/p' | tail -n 1)

if [ -n "$reported" ]; then
	# The debug-exit device gives (min(rc,127) << 1) | 1; a clean power-off
	# (fallback) gives 0. Both are fine as long as init reported a status.
	if [ "$st" != 0 ] && [ $((st >> 1)) != $((reported > 127 ? 127 : reported)) ]; then
		note "warning: qemu exit status $st does not match reported status $reported"
	fi
	exit "$reported"
fi
if [ "$st" = 124 ] || [ "$st" = 137 ]; then
	show_log
	echo "run-in-vm: error: VM timed out after ${TIMEOUT}s (use --timeout to change)" >&2
	exit 124
fi
show_log
if [ "$st" = 0 ]; then
	die "VM stopped without reporting an exit status (kernel panic or init died?)"
fi
die "qemu-system-x86_64 failed (exit status $st) before the script finished"
