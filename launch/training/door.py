"""The environment's door during training: a non-finite or misshapen step stops the run in one line naming it."""

from __future__ import annotations

import contextlib

import environments
from launch.training.guard import NonFiniteError, kept


@contextlib.contextmanager
def at_the_door(role: str, step, saved):
    """A bad reward or observation from an environment (`environments.NonFiniteStep`) stops the run as a
    `NonFiniteError` naming it; `step()` is the training step, `saved()` the last checkpoint (None: none yet)."""
    try:
        yield
    except environments.NonFiniteStep as error:
        raise NonFiniteError(
            f"the {role} environment: {error}, at training step {step()}. The run stops without a checkpoint of "
            f"this state; {kept(saved())}. Check the task's reward and observation code."
        ) from None
