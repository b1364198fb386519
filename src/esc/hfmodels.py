"""Checks shared by the Hugging Face model backends (the transformers detector, the DeBERTa
prior): which torch device to use, and whether a model source can be a folder or a hub id.

Both raise ``ValueError`` with a one-line message; each backend wraps it in its own error.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch


def resolve_device(device: str, who: str) -> torch.device:
    """``"auto"`` -> cuda when torch sees a GPU, else cpu; anything else is parsed by torch.

    :param who: the backend, for the message (``"deberta prior"``).
    """
    import torch

    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{who}: bad device {device!r} ({first}); use auto, cpu, cuda or "
                         "cuda:N") from exc
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"{who}: device {device!r} asked for but torch sees no CUDA GPU; use "
                         "device cpu or auto")
    return dev


def check_model_source(model: str, who: str, howto: str) -> None:
    """Fail early, with a clear message, on an empty name or a local folder that is not there.

    ``owner/name`` (one slash, not starting with ``.``, ``/`` or ``~``) is taken as a hub id.

    :param howto: what the user should do, appended to every message.
    """
    if not model.strip():
        raise ValueError(f"{who}: the model name is empty. {howto}")
    path = Path(model).expanduser()
    if path.exists():
        if not path.is_dir():
            raise ValueError(f"{who}: {model!r} is a file, not a model folder. {howto}")
        if not (path / "config.json").is_file():
            raise ValueError(f"{who}: no config.json in {model!r}; it is not a complete model "
                             f"folder. {howto}")
        return
    looks_local = (model.startswith((".", "/", "~")) or model.count("/") > 1
                   or (os.sep != "/" and os.sep in model))
    if looks_local:
        raise ValueError(f"{who}: model folder {model!r} does not exist. {howto}")
