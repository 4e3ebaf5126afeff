"""Shared helpers for the tests (a plain module: ``from helpers import ...``)."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np

# Bash completing LINE as a shell does after the registration command REGISTER ran in it.
_COMPLETE = """
eval "$($REGISTER becca)"
function="$(complete -p becca | sed -E 's/.*-F ([^ ]+).*/\\1/')"
COMP_LINE="$LINE"; COMP_POINT=${#COMP_LINE}; read -r -a COMP_WORDS <<< "$LINE"
[[ "$LINE" == *" " ]] && COMP_WORDS+=("")
COMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))
"$function" becca "${COMP_WORDS[$COMP_CWORD]}" "${COMP_WORDS[$COMP_CWORD - 1]}"
printf '%s\\n' "${COMPREPLY[@]}"
"""


def bash_complete(
    line: str, cwd, bin_dir, env=None, register: str = "register-python-argcomplete"
) -> list[str]:
    """The words bash completes ``line`` to, with ``bin_dir`` (holding ``becca``) first on PATH and
    ``register`` the command that prints argcomplete's registration (the README's line)."""
    env = dict(os.environ if env is None else env)
    env.update(PATH=f"{bin_dir}{os.pathsep}{env.get('PATH', '')}", LINE=line, REGISTER=register)
    done = subprocess.run(
        [shutil.which("bash") or "bash", "-c", _COMPLETE],
        capture_output=True, text=True, timeout=120, cwd=cwd, env=env, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return [word.strip() for word in done.stdout.splitlines() if word.strip()]


def random_one_hot_actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    """``steps`` one-hot actions of length ``n_actions``, each drawn uniformly from ``seed``'s generator."""
    rng = np.random.default_rng(seed)
    return np.eye(n_actions)[rng.integers(n_actions, size=steps)]


def rollout(world, actions, seed):
    """Reset ``world`` with ``seed`` and step it through ``actions``: (observations incl. the first, rewards)."""
    observations = [world.reset(seed=seed)]
    rewards = []
    for action in actions:
        observation, reward = world.step(action)
        observations.append(observation)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


def population(x, bins: int = 10) -> np.ndarray:
    """Triangular bins over [0, 1], as the worlds' PopulationCode makes them; ``x`` a scalar
    gives (bins,), an array of n values gives (n, bins)."""
    centres = np.linspace(0, 1, bins)
    return np.clip(1 - np.abs(np.asarray(x, dtype=float)[..., None] - centres) * (bins - 1), 0, 1)
