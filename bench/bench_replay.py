# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: replay's decode + triplet stage on a 640x360, 30 fps ROS 1 bag vs raw iteration.

Writes (in a temporary folder, with :func:`bench_recordings.write_bag`) ROS 1 bags of 640x360
mono8 images at 30 fps plus 30 Hz odometry, for each ``--seconds``, then in this one process
times

- baseline: raw ``AnyReader.messages()`` iteration over the image topic (bytes, no decoding);
- replay: :func:`snet_ros.tools.replay.load_triplets` at the defaults (dt 0.5 s, 15x15
  retina, 4 bins): read the poses, decode every frame, pair, resize and quantise, i.e.
  everything ``replay`` does before fitting;

and prints the replay / baseline time ratio (best of ``--repeats``), the real-time factor
(recording seconds / elapsed seconds; target >= 10x) and the peak memory traced with
tracemalloc during each, which should not grow with the recording's length.

Run: ``PYTHONPATH=. python bench/bench_replay.py [--seconds 10 20] [--repeats 3]``.
"""

import argparse
from pathlib import Path
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_recordings import FPS, HEIGHT, WIDTH, best_of, raw_pass, traced_peak, write_bag  # noqa: E402

from snet_ros.tools.replay import build_parser, load_triplets  # noqa: E402


def replay_pass(path):
    opts = build_parser().parse_args([str(path)])
    start = time.perf_counter()
    triplets, _, _, info = load_triplets(opts)
    return time.perf_counter() - start, info['n_frames_read'], len(triplets)


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=int, nargs='+', default=[10, 20])
    parser.add_argument('--repeats', type=int, default=3)
    opts = parser.parse_args(args)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        warm = write_bag(Path(tmp) / 'warm.bag', 2, 'mono8')  # imports, type codegen
        replay_pass(warm)
        for seconds in opts.seconds:
            path = Path(tmp) / f'bench_{seconds}s.bag'
            write_bag(path, seconds, 'mono8')
            mb = path.stat().st_size / 1e6
            t_raw, n = best_of(opts.repeats, raw_pass, path, False)
            t_rep, n_frames, n_trip = best_of(opts.repeats, replay_pass, path)
            assert n == n_frames == FPS * seconds
            peak_rep = traced_peak(replay_pass, path)
            peak_raw = traced_peak(raw_pass, path, False)
            rows.append((seconds, peak_rep))
            print(f'--- {seconds} s bag, mono8 {WIDTH}x{HEIGHT} @ {FPS} fps ({mb:.0f} MB): '
                  f'{n_trip} triplets')
            print(f'baseline raw iteration   {t_raw:7.3f} s  ({n / t_raw:7.0f} msg/s)')
            print(f'replay decode+triplets   {t_rep:7.3f} s  ({n / t_rep:7.0f} frame/s)')
            print(f'ratio replay / raw       {t_rep / t_raw:7.2f}x')
            print(f'real-time factor         {seconds / t_rep:7.1f}x  (target >= 10x)')
            print(f'peak traced memory       replay {peak_rep / 1e6:6.1f} MB, '
                  f'raw {peak_raw / 1e6:6.1f} MB')
    if len(rows) > 1:
        (s0, m0), (s1, m1) = rows[0], rows[-1]
        print(f'memory growth {s0} s -> {s1} s: {m1 / m0:.2f}x for {s1 / s0:.1f}x the length')


if __name__ == '__main__':
    main()
