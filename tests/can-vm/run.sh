#!/usr/bin/env bash
# A real SocketCAN test: boots Debian's kernel (which has vcan) under QEMU's software emulation,
# creates vcan0, runs a short `vpt run` that sends its steering frames on vcan0 while candump
# records them, and checks what candump captured. See docs/can-vm.md.
#
# Usage: tests/can-vm/run.sh            (from the repository root; installs what it needs)
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

need=()
command -v qemu-system-x86_64 >/dev/null || need+=(qemu-system-x86)
ls /boot/vmlinuz-*-amd64 >/dev/null 2>&1 || need+=(linux-image-amd64)
[ -x /bin/busybox ] || need+=(busybox-static)
command -v cpio >/dev/null || need+=(cpio)
command -v candump >/dev/null || need+=(can-utils)
if [ ${#need[@]} -gt 0 ]; then
  echo "installing: ${need[*]}"
  apt-get install -y --no-install-recommends "${need[@]}" >/dev/null 2>&1 \
    || { apt-get update >/dev/null && apt-get install -y --no-install-recommends "${need[@]}" >/dev/null; }
fi

kver=$(ls /lib/modules | grep -- '-amd64$' | sort -V | tail -n 1)
kernel=/boot/vmlinuz-$kver
mods=/lib/modules/$kver/kernel

echo "building a static vpt"
RUSTFLAGS="-C target-feature=+crt-static" cargo build --release --locked --target x86_64-unknown-linux-gnu \
  -p controller --bin vpt --target-dir target/static >/dev/null 2>&1
vpt=target/static/x86_64-unknown-linux-gnu/release/vpt

# The guest's file system: busybox, the CAN modules, candump with its C library, vpt and a short
# run (the park configuration and a few frames drawn by `vpt synth`).
init=$work/initramfs
mkdir -p "$init"/{bin,dev,proc,sys,lib64,lib/x86_64-linux-gnu,mods,run/frames,run/configs,run/frames-src}
cp /bin/busybox "$init/bin/"
for t in sh mount insmod ip sleep cat kill poweroff grep wc mkfifo head ls; do ln -s busybox "$init/bin/$t"; done
# The CAN modules, and vivid (the kernel's virtual video test driver) with what it needs, in
# load order: the camera path through a real V4L2 driver.
v4l2_mods="drivers/media/mc/mc.ko drivers/media/v4l2-core/videodev.ko drivers/media/rc/rc-core.ko
  drivers/media/cec/core/cec.ko drivers/media/v4l2-core/v4l2-dv-timings.ko
  drivers/media/common/v4l2-tpg/v4l2-tpg.ko drivers/media/common/videobuf2/videobuf2-common.ko
  drivers/media/common/videobuf2/videobuf2-memops.ko drivers/media/common/videobuf2/videobuf2-v4l2.ko
  drivers/media/common/videobuf2/videobuf2-vmalloc.ko drivers/media/common/videobuf2/videobuf2-dma-contig.ko
  drivers/media/test-drivers/vivid/vivid.ko"
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko $v4l2_mods; do
  f=$mods/$m
  [ -f "$f" ] || f=$(ls "$f".* 2>/dev/null | head -n 1)
  case "$f" in
    *.xz) xz -dc "$f" > "$init/mods/$(basename "$m")" ;;
    *.zst) zstd -qdc "$f" > "$init/mods/$(basename "$m")" ;;
    *) cp "$f" "$init/mods/$(basename "$m")" ;;
  esac
done
cp "$(command -v candump)" "$init/bin/candump"
cp /lib64/ld-linux-x86-64.so.2 "$init/lib64/"
cp /lib/x86_64-linux-gnu/libc.so.6 "$init/lib/x86_64-linux-gnu/"
cp "$vpt" "$init/bin/vpt"

# The run: the vehicle configuration with paths inside the guest.
mkdir -p "$init/run/lane-vision/cameras" "$init/run/rulesets" "$init/run/controller/configs" "$init/run/controller/frames"
cp lane-vision/cameras/shuttle.ron lane-vision/cameras/shuttle-pipeline.ron "$init/run/lane-vision/cameras/"
cp rulesets/park.ron "$init/run/rulesets/"
cp controller/configs/vehicle.ron "$init/run/controller/configs/"
cp controller/frames/park_steering.ron controller/frames/park_steering.dbc "$init/run/controller/frames/"
"$vpt" synth --camera lane-vision/cameras/shuttle.ron --out "$init/run/frames" --count 6 >/dev/null
frames=$(ls "$init/run/frames"/*.png | wc -l)  # the PNGs, not the camera.ron beside them

cat > "$init/init" <<'INIT'
#!/bin/sh
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in can can-raw can-dev vcan; do insmod /mods/$m.ko; done
ip link add dev vcan0 type vcan && ip link set vcan0 up
candump -L vcan0 > /run/candump.log &
dump=$!
sleep 1
cd /run/controller/configs
vpt run --config vehicle.ron --frames /run/frames --can vcan0 --fast > /run/vpt.out 2>&1
echo "VPT-STATUS $?"
sleep 1
kill $dump
cat /run/vpt.out
echo "CANDUMP-BEGIN"
cat /run/candump.log
echo "CANDUMP-END"
# SIGTERM mid-run (systemd's stop): the last frame on the bus is straight with the stop request.
candump -L vcan0 > /run/term.log &
dump=$!
sleep 1
vpt run --config vehicle.ron --frames /run/frames --can vcan0 --repeat 1000 > /run/term.out 2>&1 &
v=$!
sleep 3
kill -TERM $v
wait $v
echo "TERM-STATUS $?"
sleep 1
kill $dump
cat /run/term.out
echo "TERM-BEGIN"
cat /run/term.log
echo "TERM-END"
# vcan0 down and up mid-run: failed sends reported, the loop resumes, the final frame arrives.
vpt run --config vehicle.ron --frames /run/frames --can vcan0 --repeat 1000 > /run/down.out 2>&1 &
v=$!
sleep 2
ip link set vcan0 down
sleep 1
ip link set vcan0 up
candump -L vcan0 > /run/down.log &
dump=$!
sleep 2
kill -TERM $v
wait $v
echo "DOWN-STATUS $?"
sleep 1
kill $dump
grep -c 'CAN send failed' /run/down.out | sed 's/^/DOWN-FAILED-LINES /'
tail -n 8 /run/down.out
echo "DOWN-BEGIN"
cat /run/down.log
echo "DOWN-END"
# The reader of the log gone: a FIFO whose reader takes 300 bytes and leaves. The writes fail
# (EPIPE, not a SIGPIPE death): counted, reported, exit 1.
mkfifo /run/log.fifo
head -c 300 /run/log.fifo > /dev/null &
vpt run --config vehicle.ron --frames /run/frames --log /run/log.fifo --repeat 1000 > /run/pipe.out 2>&1 &
v=$!
sleep 3
kill -TERM $v
wait $v
echo "PIPE-STATUS $?"
grep -c 'CAN send failed' /run/pipe.out | sed 's/^/PIPE-FAILED-LINES /'
tail -n 8 /run/pipe.out
# The camera through vivid: /dev/video0 offers YUYV at webcam sizes, none of them 320x240, so
# vpt takes 640x480 and scales it down. Its test pattern has no lane: the loop holds, then
# stops, and SIGTERM ends it with the safe frame.
insmod /mods/mc.ko; insmod /mods/videodev.ko; insmod /mods/rc-core.ko; insmod /mods/cec.ko
insmod /mods/v4l2-dv-timings.ko; insmod /mods/v4l2-tpg.ko; insmod /mods/videobuf2-common.ko
insmod /mods/videobuf2-memops.ko; insmod /mods/videobuf2-v4l2.ko; insmod /mods/videobuf2-vmalloc.ko
insmod /mods/videobuf2-dma-contig.ko
insmod /mods/vivid.ko n_devs=1 node_types=0x1 num_inputs=1 input_types=0x0
ls /dev/video*
candump -L vcan0 > /run/cam.log &
dump=$!
sleep 1
vpt run --config vehicle.ron --device /dev/video0 --can vcan0 > /run/cam.out 2>&1 &
v=$!
sleep 6
kill -TERM $v
wait $v
echo "CAM-STATUS $?"
sleep 1
kill $dump
cat /run/cam.out
echo "CAM-BEGIN"
cat /run/cam.log
echo "CAM-END"
# candump piped into vpt can decode, as into cantools decode: a short run's frames decoded by
# identifier from the park DBC as they arrive. The group keeps candump's pid, to stop it.
{ candump -L vcan0 & echo $! > /run/pipe-dump.pid; wait; } \
  | vpt can decode -s --dbc /run/controller/frames/park_steering.dbc --checksum CHECKSUM=xor > /run/decode.out 2> /run/decode.err &
dec=$!
sleep 1
vpt run --config vehicle.ron --frames /run/frames --can vcan0 --fast > /run/decode-run.out 2>&1
sleep 1
kill $(cat /run/pipe-dump.pid)
wait $dec
echo "DECODE-STATUS $?"
echo "DECODE-BEGIN"
cat /run/decode.out /run/decode.err
echo "DECODE-END"
poweroff -f
INIT
chmod +x "$init/init"
(cd "$init" && find . | cpio -o -H newc 2>/dev/null | gzip -1) > "$work/initrd.gz"

echo "booting $kernel under TCG"
timeout 300 qemu-system-x86_64 -machine q35,accel=tcg -m 512 -smp 1 -kernel "$kernel" -initrd "$work/initrd.gz" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init" -nographic -no-reboot -nic none > "$work/console.log" 2>&1 || true
tr -d '\r' < "$work/console.log" > "$work/console.txt"

status=$(grep -o 'VPT-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
captured=$(sed -n '/CANDUMP-BEGIN/,/CANDUMP-END/p' "$work/console.txt" | grep -c ' vcan0 120#' || true)
echo "vpt exit status: ${status:-none}; frames: $frames; steering frames captured on vcan0: $captured"
if [ "${status:-1}" != 0 ] || [ "$captured" -ne $((frames + 1)) ]; then
  echo "FAILED: expected vpt to exit 0 and $((frames + 1)) frames on vcan0 (one per image and a final straight one)"
  tail -n 40 "$work/console.txt"
  exit 1
fi
# The frames decode as the vehicle's description says: the last one is straight with the stop request.
last=$(sed -n '/CANDUMP-BEGIN/,/CANDUMP-END/p' "$work/console.txt" | grep ' vcan0 120#' | tail -n 1 | awk '{print $3}')
# The safe frame, decoded: straight, the stop request, a valid checksum.
safe_line() {
  echo "$1" | grep -q 'STEER_ANGLE_CMD: 0.0 deg,' && echo "$1" | grep -q 'STOP_REQUEST: stop,' && echo "$1" | grep -q ') checksum ok$'
}
decoded=$("$vpt" can decode -s --frame controller/frames/park_steering.ron "$last")
safe_line "$decoded" || { echo "FAILED: the last frame $last decodes as: $decoded"; exit 1; }

# The safe frame of a section of the console: the last steering frame between its markers.
last_of() {
  sed -n "/$1-BEGIN/,/$1-END/p" "$work/console.txt" | grep ' vcan0 120#' | tail -n 1 | awk '{print $3}'
}
is_safe() {
  local d
  d=$("$vpt" can decode -s --frame controller/frames/park_steering.ron "$1")
  safe_line "$d"
}
term_status=$(grep -o 'TERM-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
term_frames=$(sed -n '/TERM-BEGIN/,/TERM-END/p' "$work/console.txt" | grep -c ' vcan0 120#' || true)
echo "SIGTERM mid-run: vpt exit status ${term_status:-none}; frames on vcan0: $term_frames"
if [ "${term_status:-1}" != 0 ] || [ "$term_frames" -lt 5 ] || ! grep -q 'stopped by SIGTERM' "$work/console.txt" \
  || ! is_safe "$(last_of TERM)"; then
  echo "FAILED: SIGTERM mid-run should end with exit 0, 'stopped by SIGTERM' and the safe frame last"
  sed -n '/TERM-BEGIN/,/TERM-END/p' "$work/console.txt" | tail -n 5
  exit 1
fi
down_status=$(grep -o 'DOWN-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
down_failed=$(grep -o 'DOWN-FAILED-LINES [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
down_frames=$(sed -n '/DOWN-BEGIN/,/DOWN-END/p' "$work/console.txt" | grep -c ' vcan0 120#' || true)
echo "vcan0 down for 1 s: vpt exit status ${down_status:-none}; failed sends reported: ${down_failed:-0}; frames after it came back: $down_frames"
if [ "${down_status:-0}" != 1 ] || [ "${down_failed:-0}" -lt 1 ] || [ "$down_frames" -lt 5 ] || ! is_safe "$(last_of DOWN)"; then
  echo "FAILED: with vcan0 down mid-run vpt should report the failed sends, resume, end with the safe frame and exit 1"
  sed -n '/DOWN-STATUS/,/DOWN-END/p' "$work/console.txt" | tail -n 12
  exit 1
fi
pipe_status=$(grep -o 'PIPE-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
pipe_failed=$(grep -o 'PIPE-FAILED-LINES [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
echo "log reader gone: vpt exit status ${pipe_status:-none}; failed writes reported: ${pipe_failed:-0}"
if [ "${pipe_status:-0}" != 1 ] || [ "${pipe_failed:-0}" -lt 1 ]; then
  echo "FAILED: with the log's reader gone vpt should report the failed writes and exit 1 (141 is a SIGPIPE death)"
  sed -n '/PIPE-STATUS/,/CAM-STATUS/p' "$work/console.txt" | head -n 12
  exit 1
fi
cam_status=$(grep -o 'CAM-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
cam_frames=$(sed -n '/CAM-BEGIN/,/CAM-END/p' "$work/console.txt" | grep -c ' vcan0 120#' || true)
cam_summary=$(sed -n '/CAM-STATUS/,/CAM-BEGIN/p' "$work/console.txt" | grep -m1 '^frames ' || true)
cam_format=$(sed -n '/CAM-STATUS/,/CAM-BEGIN/p' "$work/console.txt" | grep -m1 '^camera /dev/video0' || true)
echo "camera through vivid: vpt exit status ${cam_status:-none}; ${cam_format:-no camera line}; frames on vcan0: $cam_frames; summary: ${cam_summary:-none}"
if [ "${cam_status:-1}" != 0 ] || [ "$cam_frames" -lt 5 ] || ! echo "$cam_summary" | grep -q '(bad 0,' \
  || ! echo "$cam_format" | grep -q 'YUYV 640x480, scaled to 320x240' || ! is_safe "$(last_of CAM)"; then
  echo "FAILED: vpt run --device /dev/video0 should read vivid's frames (none bad), send a frame for each and end with the safe frame"
  sed -n '/CAM-STATUS/,/CAM-END/p' "$work/console.txt" | head -n 30
  exit 1
fi
dec_status=$(grep -o 'DECODE-STATUS [0-9]*' "$work/console.txt" | awk '{print $2}' || true)
dec_lines=$(sed -n '/DECODE-BEGIN/,/DECODE-END/p' "$work/console.txt" | grep -c ' vcan0 120#[0-9A-F]* :: PARK_STEERING(' || true)
dec_last=$(sed -n '/DECODE-BEGIN/,/DECODE-END/p' "$work/console.txt" | grep ' :: PARK_STEERING(' | tail -n 1)
echo "candump -L vcan0 | vpt can decode --dbc park_steering.dbc: exit status ${dec_status:-none}; frames decoded: $dec_lines"
echo "  last: $dec_last"
if [ "${dec_status:-1}" != 0 ] || [ "$dec_lines" -ne $((frames + 1)) ] || ! safe_line "$dec_last"; then
  echo "FAILED: candump piped into vpt can decode should decode each of the $((frames + 1)) frames by identifier, the last one safe"
  sed -n '/DECODE-BEGIN/,/DECODE-END/p' "$work/console.txt" | head -n 20
  exit 1
fi
echo "CAN VM test passed: 6 passed, 0 failed"
