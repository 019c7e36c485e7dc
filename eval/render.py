"""Renders a checkpoint's deterministic policy off-screen into an MP4.

    python eval/render.py --ckpt runs/<run>            # the run's latest checkpoint
    python eval/render.py --ckpt runs/<group>/seed3    # seed 3 of a group trained with num_seeds > 1
    python eval/render.py --ckpt runs/<run>/checkpoints/ckpt-100000.pt --episodes 3 --seed 1

`MUJOCO_GL` is the user's when set; otherwise the first of egl, osmesa that works.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from environments import rendering  # noqa: E402
from eval.arguments import OneLineParser  # noqa: E402


class RenderError(ValueError):
    """Input render.py cannot turn into a video; the message says what would work."""


def load_actor(state: dict, env, device: str = "cpu"):
    """The deterministic actor a loaded checkpoint holds, for `env`."""
    import agents
    from agents import registry
    from launch.training import checkpoints

    saved = checkpoints.saved_config(state)
    if state.get("seed_index") is None:
        from launch.training.resolve import SEED_DIR

        where = os.path.dirname(os.path.dirname(state["path"]))
        seeds = ", ".join(os.path.join(where, SEED_DIR.format(s)) for s in saved["seeds"])
        raise RenderError(f"{state['path']} holds a group of {len(saved['seeds'])} seeds: pass --ckpt one of {seeds}.")
    config = registry.resolve(saved["agent"])
    agent = checkpoints.saved_agent(state)
    try:
        return agents.evaluation_actor(config, env, agent, device=device, seed_index=state["seed_index"])
    except (RuntimeError, KeyError) as error:  # load_state_dict's many-line "size mismatch for ...".
        detail = next((line.strip() for line in str(error).splitlines() if "mismatch" in line or "Missing" in line), "")
        raise RenderError(
            f"{state['path']}: its policy weights do not fit the networks its saved agent config describes "
            f"({detail or type(error).__name__}); the checkpoint was edited, or written by another version of the "
            "agent: render it from the commit that trained it."
        ) from None


def default_output(path: str, seed: int, group_seed: int | None = None) -> str:
    """`<workdir>/videos/<ckpt>-seed<seed>.mp4`; for one seed of a group, in that seed's workdir."""
    from launch.training.resolve import SEED_DIR

    folder = os.path.dirname(path)
    if os.path.basename(folder) == "checkpoints":
        folder = os.path.dirname(folder)
    if group_seed is not None:
        folder = os.path.join(folder, SEED_DIR.format(group_seed))
    stem = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(folder, "videos", f"{stem}-seed{seed}.mp4")


def _args(argv):
    parser = OneLineParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ckpt", required=True, help="checkpoint file, checkpoints/ folder or run workdir")
    parser.add_argument("--episodes", type=int, default=1, help="episodes in the video (>= 1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="the .mp4 to write (default: <workdir>/videos/<ckpt>-seed<seed>.mp4)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--camera", help="camera id or name; -1 is the free camera (default: the task's own)")
    parser.add_argument("--max-steps", type=int, help="cut each episode after this many steps")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.max_steps is not None and args.max_steps < 1:
        parser.error(f"--max-steps must be >= 1, got {args.max_steps}")
    if args.width <= 0 or args.height <= 0 or args.width % 2 or args.height % 2:
        parser.error(f"--width and --height must be even and positive (H.264), got {args.width}x{args.height}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = _args(argv)
    from launch.training import checkpoints, video

    env = None
    try:
        # mmap: the replay buffer is not copied into memory (its bytes are read once, for the checksums).
        state = checkpoints.load(args.ckpt, map_location="cpu", mmap=True)
        config, path = checkpoints.saved_config(state), state["path"]
        seeds, index = config.get("seeds") or [config["seed"]], state["seed_index"]
        group_seed = seeds[index] if len(seeds) > 1 and index is not None else None
        out = args.out or default_output(path, args.seed, group_seed)
        video.check_writable(out)
        backend = rendering.probe_backend()
        import environments

        try:
            env = environments.make(
                config["env"], seed=args.seed, action_repeat=config["action_repeat"], time_limit=config["time_limit"]
            )
        except ValueError as error:
            raise RenderError(f"the checkpoint's task cannot be made here: {error}") from None
        camera = env.check_render(args.height, args.width, args.camera)
        actor = load_actor(state, env)
    except (checkpoints.CheckpointError, RenderError, OSError, RuntimeError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        if env is not None:
            env.close()
        return 2
    print(f"Rendering with MUJOCO_GL={backend}", flush=True)
    interrupted = threading.Event()  # Set by a stop signal; the render's loop stops at its next step.
    stopped_by: list[int] = []
    stops = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)  # Ctrl-C, `kill PID`, a closed terminal.
    previous = {s: signal.signal(s, lambda signum, _: (stopped_by.append(signum), interrupted.set())) for s in stops}
    try:
        episodes = video.record(
            env,
            actor,
            out,
            episodes=args.episodes,
            height=args.height,
            width=args.width,
            camera=camera,
            max_steps=args.max_steps,
            stop=interrupted.is_set,
        )
    except KeyboardInterrupt:
        signum = stopped_by[0] if stopped_by else signal.SIGINT
        how = "Interrupted" if signum == signal.SIGINT else f"Stopped by {signal.Signals(signum).name}"
        print(f"{how}: no video written ({out} is left as it was).", file=sys.stderr)
        env.close()
        return 128 + signum
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    for i, (episode_return, steps) in enumerate(episodes):
        print(f"episode {i}: return {episode_return:.1f} in {steps} steps")
    print(f"Wrote {out} ({env.frame_rate:g} fps, {args.width}x{args.height}) from {path}")
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
