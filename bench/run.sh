#!/usr/bin/env bash
# Builds the benchmarks (release flags) and rewrites docs/performance.md with fresh
# figures from this machine.
#   bench/run.sh [MiB]   (stream size per benchmark, default 128)
set -euo pipefail
cd "$(dirname "$0")/.."
mib=${1:-128}

./scripts/setup-deps.sh
./scripts/build.sh build/bench -DCMAKE_BUILD_TYPE=Release -DSTEPCAL_BUILD_TESTS=OFF
cmake --build build/bench --target bench_xbus_decode bench_sim bench_device_latency bench_storage bench_foot bench_pocket bench_end_to_end stepcal -- --quiet

cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
cores=$(nproc)
mem=$(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo)
compiler=$(c++ --version | head -1)
load=$(cut -d' ' -f1-3 /proc/loadavg)
decode=$(build/bench/bench/bench_xbus_decode "$mib")
sim=$(build/bench/bench/bench_sim calibration)
device=$(build/bench/bench/bench_device_latency 10)
storage=$(build/bench/bench/bench_storage)
foot=$(build/bench/bench/bench_foot 200)
pocket=$(build/bench/bench/bench_pocket 100)
end_to_end=$(build/bench/bench/bench_end_to_end build/bench/app/stepcal 4 11)

cat > docs/performance.md <<DOC
# Performance

Measured figures only; each section names the command that reproduces it. Timings are
the best of 5 runs on one core; the limits (memcpy, memchr over the same buffer) are
measured in the same run on the same machine.

Machine: ${cpu:-unknown CPU}, ${cores} cores, ${mem} RAM; ${compiler}; Release build
(-O3). Generated $(date -u +%Y-%m-%d) by \`bench/run.sh ${mib}\`. The machine is a shared
virtual one: repeated runs differ by up to about 20 % (for example the foot INS measured
1.56–1.81 M samples/s and the pocket INS 5.7–7.9 M samples/s on 2026-12-17). Load average
when this run started (1, 5, 15 min): ${load}; other work on the machine lowers every figure,
the limits beside them included.

## Xbus decoding (drivers/xbus)

Parser (framing, checksum, resynchronisation) and the parser plus MTData2 decoding into a
reused \`Packet\`, over one in-memory buffer of ${mib} MiB; the "4 KiB chunks" row feeds the
same stream as a serial port would hand it over. Command: \`build/bench/bench/bench_xbus_decode ${mib}\`.
${decode}

## Simulator (drivers/sim)

Generation speed for two IMUs at 100 Hz (target: at least 100× real time), single
thread. The limit here is the work itself: the sensor model integrates each IMU's true
motion at 1 kHz (ten trajectory evaluations per output sample). Command:
\`build/bench/bench/bench_sim calibration\`.

${sim}

## Device sessions (drivers/device)

Latency from the bytes of a packet written to a pseudo-terminal to the packet handed to
the application, and the CPU the host side needs, while streaming two IMUs at 100 Hz and
at 1 kHz each. Wall-clock pace (no faster than a real device); the tail of the latency is
the scheduler's (a loaded 2-core machine shows it). Command:
\`build/bench/bench/bench_device_latency 10\`.

${device}

## Recording into the database (storage)

Two IMUs at 100 Hz with the simulated devices' default MTData2 (69-byte frames) recorded as
raw chunks, one transaction per chunk, as fast as it goes into a database in the temp
folder; best of 3 by CPU time (the fsync-per-chunk row: one run of 2 minutes). "CPU / walk
time" is the share of one core a real-time recording of that walk costs (target: under
2 % for 20 minutes). "Bytes written" counts what went to write() (WAL frames of whole
pages plus checkpoints); "file growth" is the database plus its WAL. The latency tail is
the checkpoints' fsync. Command: \`build/bench/bench/bench_storage\`.

${storage}

## Foot INS (nav/foot)

Samples per second through the whole foot INS on one core — input checks, GLRT
detector, stance gate, strapdown, 15-state error-state Kalman filter with its
zero-velocity updates, strides — for the simulated foot IMU of the \`calibration\` walk
at 200 Hz (target: at least 2 M samples/s, 10 000× real time). The smoother row is
post-processing (one 15×15 LDLT per sample). Command: \`build/bench/bench/bench_foot 200\`.

${foot}

## Pocket INS and calibration (nav/pocket, nav/calibration)

Samples per second through the pocket INS on one core — input checks, stillness and
gyro bias, attitude filter, mounting, thigh pitch, gait cycles, activities, dead
reckoning — alone and with the online hybrid calibration (pairing, exclusion and outlier
rules, Eq. 2, drift monitor, the model handed back every 0.1 s), for the simulated thigh
IMU of the \`building\` walk at 100 Hz (target: at least 5 M samples/s). Command:
\`build/bench/bench/bench_pocket 100\`.

${pocket}

## The program end to end (app)

A whole two-IMU walk through the stepcal program as separate commands, each a child
process measured by wait4(): wall time, CPU time (user + system), peak resident memory
(max RSS). "CPU / walk time" is the share of one core the step costs per second of
walking (the limit is 100 %). The first recording row replays the walk as fast as the
simulated devices can be read over two pseudo-terminals (the simulator's own cost is
listed apart); the last one records a minute at the wall clock's pace, as a user does,
where every packet wakes the program up: that row is the real cost of recording (two IMUs
at 100 Hz: 200 wake-ups per second; \`perf record -e cpu-clock\` puts the largest share of it
in the kernel's context switch on this paravirtualised VM, not in stepcal's code). Command:
\`build/bench/bench/bench_end_to_end build/bench/app/stepcal 4 11\`.

${end_to_end}
DOC
echo "wrote docs/performance.md"
