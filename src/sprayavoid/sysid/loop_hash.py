"""The loop hash: which version of the closed-loop code a profile was identified with.

:func:`loop_code_hash` hashes the syntax trees (docstrings removed) of the modules the drift
test flies, listed in :data:`_LOOP_MODULES`; a profile records it in ``provenance.loop_hash``
and :func:`sprayavoid.sysid.profile.load_profile` warns when it differs.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from importlib import resources

_LOOP_MODULES = (
    ("sim", "core.py"), ("sim", "flight.py"), ("control", "cascade.py"), ("control", "guidance.py"),
    ("vehicle", "gains.py"), ("vehicle", "dynamics.py"), ("vehicle", "rotors.py"), ("vehicle", "tank.py"),
    ("sysid", "drift.py"),
)


@functools.cache
def loop_code_hash() -> str:
    """Hash of the code of the closed loop the drift test flies (dynamics, cascade, guidance).

    :meth:`Vehicle.dynamics_hash` covers the vehicle's *parameters*; this covers the *code*. It
    hashes each module's syntax tree without docstrings, so comments, docstrings and formatting
    do not count. A profile identified with a different loop gets a :class:`~sprayavoid.sysid.profile.ProfileWarning` on load.
    """
    h = hashlib.sha256()
    root = resources.files("sprayavoid")
    for pkg, name in _LOOP_MODULES:
        tree = ast.parse((root / pkg / name).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            first = body[0] if isinstance(body, list) and body else None
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                node.body = body[1:] or [ast.Pass()]
        h.update(f"{pkg}/{name}\0".encode())
        h.update(ast.dump(tree, annotate_fields=False).encode())
    return h.hexdigest()[:16]
