"""Other planar OP3 descriptions than the project's own: URDF files a user passes with `--urdf PATH`.

A file is checked (Pinocchio loads it; the joints are the solver's, in its order; the frames the
problem uses exist), copied into the user data folder under the digest of its text, and from then on
named `file-<digest>` wherever a condition's `description` names the project's own descriptions ("paper",
"urdf"). The name goes into the condition, hence into the storage key, so results of different
descriptions never mix, and worker processes load the same text from the copy. Only the masses,
inertias and link geometry come from the file: joint, torque and speed limits and the collision
primitives (`op3.Capsule`) stay the project's.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from bsb_explorer import paths

NAME = re.compile(r"^file-[0-9a-f]{16}$")


def _folder() -> Path:
    return paths.data_dir() / "descriptions"


def check(urdf: str) -> None:
    """Raise ValueError unless `urdf` is a planar OP3 the solver can use."""
    from bsb_explorer.models import op3  # Pinocchio: not for a condition's validation

    try:
        model = op3.load_model(urdf)
    except Exception as err:  # Pinocchio raises its own types for unreadable XML
        raise ValueError(f"not a URDF Pinocchio can load: {err}") from None
    joints, expected = list(model.names)[1:], list(op3.JOINT_NAMES)
    if joints != expected:
        raise ValueError(f"the joints must be {', '.join(expected)} in this order (as `bsb-explorer model urdf "
                         f"op3` prints them), not {', '.join(joints)}")
    frames = {*op3.SOLE_FRAMES.values(), *op3.HAND_FRAMES, *op3.CLEARANCE_FRAMES}
    if missing := sorted(f for f in frames if not model.existFrame(f)):
        raise ValueError(f"the description lacks the frames {', '.join(missing)}")


def register(path: str | Path) -> str:
    """Check the URDF at `path`, keep a copy, and return its name for a condition's `description`."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read {path}: {err}") from None
    check(text)
    name = f"file-{hashlib.sha256(text.encode()).hexdigest()[:16]}"
    target = _folder() / f"{name}.urdf"
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_suffix(".part")
        partial.write_text(text, encoding="utf-8")
        partial.replace(target)  # atomic: a worker never reads half a file
    return name


def is_registered(name: str) -> bool:
    """Whether `name` is a registered file's (`register`) on this machine."""
    return bool(NAME.match(name)) and (_folder() / f"{name}.urdf").is_file()


def urdf(description: str) -> str:
    """The URDF text of a description name: the project's own ("paper", "urdf") or a registered file."""
    if description in ("paper", "urdf"):
        from bsb_explorer.models import op3

        return op3.planar_urdf(description)
    if not is_registered(description):
        raise ValueError(f"unknown OP3 description {description!r}: pass the file with --urdf PATH first")
    return (_folder() / f"{description}.urdf").read_text(encoding="utf-8")
