"""Renders a checkpoint's deterministic policy off-screen into an MP4.

    python eval/render.py --ckpt runs/<run>            # the run's latest checkpoint
    python eval/render.py --ckpt runs/<run>/checkpoints/ckpt-100000.pt --episodes 3 --seed 1

`MUJOCO_GL` is the user's when set; otherwise the first of egl, osmesa that works.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from environments import rendering  # noqa: E402


def load_policy(ckpt: str, device: str = "cpu"):
    """`(policy, config, checkpoint path)` rebuilt from a checkpoint and its saved config."""
    import torch

    from agents.networks import TanhGaussianPolicy
    from launch import checkpoints

    path = checkpoints.resolve(ckpt)
    try:
        # mmap: only the policy's bytes are read, not the replay buffer's.
        state = torch.load(path, map_location=device, weights_only=True, mmap=True)
        config = checkpoints.saved_config(state)
        weights = state["agent"]["learner"]["policy"]
    except Exception as error:  # noqa: BLE001 - any failure means this file is unusable.
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise checkpoints.CheckpointError(f"Checkpoint {path} is corrupt or not a checkpoint ({reason}).") from None
    out_dim, hidden = weights["net.0.weight"].shape[1], config["agent"]["hidden"]
    policy = TanhGaussianPolicy(out_dim, weights[f"net.{2 * len(hidden)}.weight"].shape[0] // 2, tuple(hidden))
    policy.load_state_dict(weights)
    return policy.eval(), config, path


def default_output(path: str, seed: int) -> str:
    folder = os.path.dirname(path)
    if os.path.basename(folder) == "checkpoints":
        folder = os.path.dirname(folder)
    stem = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(folder, "videos", f"{stem}-seed{seed}.mp4")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ckpt", required=True, help="checkpoint file, checkpoints/ folder or run workdir")
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="the .mp4 to write (default: <workdir>/videos/<ckpt>-seed<seed>.mp4)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--camera", help="camera id or name (default: the task's tracking camera)")
    parser.add_argument("--max-steps", type=int, help="cut each episode after this many steps")
    args = parser.parse_args(argv)

    from launch import checkpoints

    try:
        policy, config, path = load_policy(args.ckpt)
        out = args.out or default_output(path, args.seed)
        from launch import video

        video.check_writable(out)
        backend = rendering.probe_backend()
    except (checkpoints.CheckpointError, OSError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"Rendering with MUJOCO_GL={backend}", flush=True)

    import environments
    from agents.actors import FeedForwardActor

    env = environments.make(
        config["env"], seed=args.seed, action_repeat=config["action_repeat"], time_limit=config["time_limit"]
    )
    camera = int(args.camera) if args.camera and args.camera.isdigit() else args.camera
    actor = FeedForwardActor(policy, deterministic=True)
    episodes = video.record(
        env,
        actor,
        out,
        episodes=args.episodes,
        height=args.height,
        width=args.width,
        camera=camera,
        max_steps=args.max_steps,
    )
    for i, (episode_return, steps) in enumerate(episodes):
        print(f"episode {i}: return {episode_return:.1f} in {steps} steps")
    print(f"Wrote {out} ({env.frame_rate:g} fps, {args.width}x{args.height}) from {path}")
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
