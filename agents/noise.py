"""Each seed's random draws from its own generator, and a tape that replays them inside a compiled update.

`SeedNoise` is the list of a group's generators (seed k's at index k, as checkpoints save
them) with one way to draw: `normal(shape, like)`, seed k's slice from generator k. A
compiled graph cannot call a `torch.Generator`, so a compiled update is fed its noise: the
same shapes, drawn from the same generators in the same order before the graph runs
(`draw`), and served back in order while it runs (`replaying`). The values are the ones
the eager update would have drawn, so both paths see the same noise.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch


class SeedNoise(list):
    """One `torch.Generator` per seed; standard normal draws `[K, ...]`, seed k's from generator k."""

    def __init__(self, generators: Sequence[torch.Generator] = ()):
        super().__init__(generators)
        self._tape: list[torch.Tensor] | None = None  # Draws to serve, in order (a compiled update's).
        self._shapes: list[tuple[tuple[int, ...], torch.dtype]] | None = None  # What was drawn, when recording.
        self.mismatch: str | None = None  # How the last update's draws differed from its tape, if they did.

    @classmethod
    def derived_from(cls, generators: Sequence[torch.Generator], device: torch.device) -> SeedNoise:
        """A generator on `device` per seed, seeded from that seed's own (host) generator's stream."""
        return cls(derive_generators(generators, device))

    def normal(self, shape: Sequence[int], like: torch.Tensor) -> torch.Tensor:
        """Standard normal noise of `shape` (`[K, ...]`) with `like`'s dtype and device.

        While replaying, the tape's next draw; one the tape does not have (it ran out, or its next draw is of
        another shape) is drawn from the generators instead and noted in `mismatch`: the tape never pops past
        its end, and the update goes on with noise of the right shape.
        """
        if self._tape is not None:
            if torch.compiler.is_compiling():  # Traced from its own branch's tape; checked where it runs eagerly.
                return self._tape.pop(0)
            wanted = tuple(shape)
            if self._tape and tuple(self._tape[0].shape) == wanted and self._tape[0].dtype == like.dtype:
                return self._tape.pop(0)
            self.mismatch = self.mismatch or (
                f"a draw of shape {wanted} where the tape had "
                + (f"one of {tuple(self._tape[0].shape)}" if self._tape else "none left")
            )
        if self._shapes is not None:
            self._shapes.append((tuple(shape), like.dtype))
        return draw_normal(self, tuple(shape), like.dtype, like.device)

    def record(self) -> None:
        """Starts noting the shape of every draw (`recorded()` returns them)."""
        self._shapes = []

    def recorded(self) -> list[tuple[tuple[int, ...], torch.dtype]]:
        """The draws since `record()`, in order; stops recording."""
        shapes, self._shapes = self._shapes or [], None
        return shapes

    def draw(self, shapes: Sequence[tuple[tuple[int, ...], torch.dtype]], device: torch.device) -> list[torch.Tensor]:
        """The draws of `shapes`, in order, exactly as `normal` would have made them one by one."""
        return [draw_normal(self, shape, dtype, device) for shape, dtype in shapes]

    def replaying(self, tape: list[torch.Tensor]) -> None:
        """Serves `tape`'s draws, in order, to the next calls of `normal` (a compiled update's noise)."""
        self._tape = list(tape)  # (`mismatch` is reset by the caller, outside a compiled graph: it is traced.)

    def stop_replaying(self) -> None:
        """Draws from the generators again; draws the tape held but the update never asked for are a mismatch."""
        if self._tape:
            self.mismatch = self.mismatch or f"{len(self._tape)} draw(s) of the tape left unused"
        self._tape = None


def derive_generators(generators: Sequence[torch.Generator], device: torch.device) -> list[torch.Generator]:
    """One generator on `device` per generator of `generators`, seeded from the next draw of its stream."""
    return [torch.Generator(device).manual_seed(int(torch.randint(2**62, (), generator=g))) for g in generators]


def draw_normal(generators: Sequence[torch.Generator], shape, dtype, device) -> torch.Tensor:
    """Standard normal noise of `shape` `[K, ...]`, slice k from `generators[k]`."""
    eps = torch.empty(shape, dtype=dtype, device=device)
    for k, generator in enumerate(generators):
        eps[k].normal_(generator=generator)
    return eps
