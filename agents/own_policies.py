"""``--policies py:MODULE:NAME``: a controller or policy of one's own, from Python code.

NAME is an attribute of the importable MODULE (a dotted module name on ``sys.path``, as
``python -m`` takes one: the directory that holds it goes on ``PYTHONPATH``): a policy (what
`agents.baselines.Policy` asks: a ``name``, ``env_kwargs`` and SB3's ``predict``), or a class or
function that returns one when called without arguments. Importing MODULE runs it: this is for
one's own code, as ``python -m`` is; shipped and downloaded policies are policy directories,
which load without running code (`agents.policy_format`). docs/your_controller.md shows one,
`agents.examples.task_space_pid`.
"""

from __future__ import annotations

import importlib
from typing import Any

from agents.baselines import Policy
from agents.common import POLICY_OPTION_KEYS
from cablegym._core import validate_config
from cablegym.config import env_options

PREFIX = "py:"


def load_own_policy(spec: str) -> Policy:
    """The policy ``py:MODULE:NAME`` names. Raises ValueError (naming ``spec``) for a module
    that does not import, a missing NAME, an object that is not a policy, or ``env_kwargs``
    with an option that is not a policy's (the benchmark sets the task, mass and condition) or
    out of its range."""
    module_name, sep, attr = spec.removeprefix(PREFIX).partition(":")
    if not (spec.startswith(PREFIX) and module_name and sep and attr):
        raise ValueError(f"--policies {spec!r}: expected py:MODULE:NAME")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        # MODULE is a module name, found on sys.path as `python -m` finds one, not a file path.
        raise ValueError(
            f"--policies {spec}: cannot import {module_name}: {err} (MODULE is a dotted module "
            "name, not a path: add the directory that holds it to PYTHONPATH)"
        ) from None
    if not hasattr(module, attr):
        raise ValueError(f"--policies {spec}: {module_name} has no {attr}")
    found: Any = getattr(module, attr)
    factory = isinstance(found, type) or (callable(found) and not hasattr(found, "predict"))
    try:
        policy = found() if factory else found
    except TypeError as err:  # a function that needs arguments (py:os:system)
        raise ValueError(
            f"--policies {spec}: {attr} is called without arguments to make the policy, and "
            f"that failed: {err}"
        ) from None
    missing = [
        what
        for what, ok in (
            ("a name (str)", isinstance(getattr(policy, "name", None), str)),
            ("env_kwargs (dict)", isinstance(getattr(policy, "env_kwargs", None), dict)),
            ("predict", callable(getattr(policy, "predict", None))),
        )
        if not ok
    ]
    if missing:
        raise ValueError(f"--policies {spec}: not a policy: it lacks {', '.join(missing)}")
    foreign = sorted(set(policy.env_kwargs) - set(POLICY_OPTION_KEYS))
    if foreign:
        raise ValueError(
            f"--policies {spec}: env_kwargs {', '.join(foreign)} are not a policy's options "
            f"(the benchmark sets the rest); a policy's are {', '.join(POLICY_OPTION_KEYS)}"
        )
    try:
        validate_config(env_options(**policy.env_kwargs))
    except (ValueError, TypeError) as err:
        err.add_note(f"--policies {spec}'s env_kwargs")
        raise
    return policy
