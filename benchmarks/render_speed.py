"""Off-screen rendering speed: frames per second at a few sizes, and one whole episode.

    python benchmarks/render_speed.py [--frames 200] [--tasks dmc:walker-walk gym:Walker2d-v5]

Each frame is one environment step plus one render, as `eval/render.py` does.
Prints the GL backend, then frames/s per task and size, then the time to render
a 1000-step dmc:walker-walk episode at 320x240 into an MP4.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from environments import rendering  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--tasks", nargs="+", default=["dmc:walker-walk", "gym:Walker2d-v5"])
    args = parser.parse_args()
    backend = rendering.probe_backend()
    import numpy as np

    import environments
    from agents.actors import FeedForwardActor
    from agents.networks import TanhGaussianPolicy
    from launch.training import video

    print(f"MUJOCO_GL={backend}")
    print(f"{'task':<20}{'size':>10}{'frames/s':>10}")
    for name in args.tasks:
        env = environments.make(name, seed=0)
        zero = np.zeros(env.action_spec().shape, np.float32)
        for height, width in ((480, 640), (240, 320)):
            env.reset()
            env.render(height, width)  # Context creation is not timed.
            start = time.perf_counter()
            for _ in range(args.frames):
                if env.step(zero).last():
                    env.reset()
                env.render(height, width)
            fps = args.frames / (time.perf_counter() - start)
            print(f"{name:<20}{f'{width}x{height}':>10}{fps:>10.1f}")
        env.close()
    env = environments.make("dmc:walker-walk", seed=0)
    obs_dim, act_dim = env.observation_spec().shape[0], env.action_spec().shape[0]
    actor = FeedForwardActor(TanhGaussianPolicy(obs_dim, act_dim), deterministic=True)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        video.record(env, actor, os.path.join(tmp, "episode.mp4"), height=240, width=320)
        print(f"1000-step dmc:walker-walk episode at 320x240 to MP4: {time.perf_counter() - start:.1f} s")
    env.close()


if __name__ == "__main__":
    main()
