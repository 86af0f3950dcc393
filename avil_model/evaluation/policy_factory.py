"""`PolicyFactory`: a policy of your own in the evaluation, by import path.

`avil-eval --policy package.module:factory` evaluates the policy that `factory` returns
beside AVIL and the baseline, on the same trials, into the same results and report. The
interface is the rollout's (`avil_model.evaluation.rollout`), the one AVIL and the baseline
implement:

- **factory**: a callable `factory(**options) -> policy`; `options` are the
  `--policy-option KEY=VALUE` pairs, as strings. It is called once here, to check it and
  learn the policy's name, then once in each worker process (on a Ray cluster: on each
  node, so what it reads must be there), and its policy runs every trial of that worker.
- **policy**: `needs_camera: bool` (False: `observation.rgb` is None, and no image is
  rendered for it); `start(description, joint_targets_rad)`, called before each trial with
  the station's camera intrinsics, camera pose and rates (`StationDescription`) and the
  joint targets the arm holds at its start pose: reset any state of the last trial there;
  `act(observation) -> (6,) joint targets in rad` once per camera frame, where
  `observation` is the rollout's `Observation`: `frame_index`, `rgb` ((H, W, 3) uint8, the
  station camera's image of this frame) and `joint_history_rad` ((k, 6), the last k
  measured joint vectors, oldest first, JOINT_NAMES order). The targets are reached at the
  end of the frame; the trial ends and is scored by the station, never by the policy.
- **name** (optional): a `name` attribute names the method in the results and the report;
  without one, the import path does.

A policy written for the Gymnasium environment `avil/Scoop-v0` runs through
`avil_model.evaluation.gymnasium_policy.GymnasiumPolicy`.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from avil_model.evaluation.grid import METHODS
from avil_model.evaluation.rollout import Policy

METHOD_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._:-]*")
"""What a method's name may hold: it goes into trial keys (split at /) and file names."""


@dataclass(frozen=True)
class PolicyFactory:
    """`path` (`package.module:factory`) and the options its factory is called with."""

    path: str
    options: tuple[tuple[str, str], ...] = ()

    def load(self) -> Policy:
        """Import the factory, call it with the options and check that it made a policy;
        every problem is a one-line ValueError naming the path."""
        factory = self._factory()
        options = dict(self.options)
        try:
            inspect.signature(factory).bind(**options)
        except TypeError as error:
            raise ValueError(
                f"--policy {self.path}: the factory refuses the options: {error}"
            ) from error
        except ValueError:  # no signature to check (a builtin): the call will tell
            pass
        policy = factory(**options)
        missing = [
            name
            for name, ok in (
                ("needs_camera", isinstance(getattr(policy, "needs_camera", None), bool)),
                ("start", callable(getattr(policy, "start", None))),
                ("act", callable(getattr(policy, "act", None))),
            )
            if not ok
        ]
        if missing:
            raise ValueError(
                f"--policy {self.path}: the factory returned a {type(policy).__name__}, not a "
                f"policy: it lacks {', '.join(missing)} (see avil_model.evaluation.Policy)"
            )
        return policy

    def method_name(self, policy: Policy) -> str:
        """The policy's `name`, else the import path: checked to be a usable method name."""
        name = getattr(policy, "name", None) or self.path
        if not isinstance(name, str) or not METHOD_NAME.fullmatch(name):
            raise ValueError(
                f"--policy {self.path}: method name {name!r}: letters, digits and . _ : - only"
            )
        if name in METHODS:
            raise ValueError(f"--policy {self.path}: method name {name!r} is a built-in method's")
        return name

    def _factory(self) -> Callable[..., Any]:
        module_name, colon, attribute = self.path.partition(":")
        if not colon or not module_name or not attribute:
            raise ValueError(f"--policy {self.path!r}: give it as package.module:factory")
        try:
            module = importlib.import_module(module_name)
        except ImportError as error:
            raise ValueError(
                f"--policy {self.path}: cannot import {module_name}: {error}"
            ) from error
        factory = getattr(module, attribute, None)
        if factory is None:
            raise ValueError(f"--policy {self.path}: module {module_name} has no {attribute}")
        if not callable(factory):
            raise ValueError(f"--policy {self.path}: {attribute} is a {type(factory).__name__}")
        return factory


def parse_options(pairs: list[str]) -> tuple[tuple[str, str], ...]:
    """`KEY=VALUE` strings as (key, value) pairs; a one-line error for anything else."""
    options = []
    for pair in pairs:
        key, equals, value = pair.partition("=")
        if not equals or not key.isidentifier():
            raise ValueError(f"--policy-option {pair!r}: give it as KEY=VALUE, KEY a name")
        options.append((key, value))
    return tuple(options)
