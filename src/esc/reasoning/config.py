"""Configuration of the reasoning node and ``esc prior``."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param
from esc.perception.prompts import MP3D_OBJECTS, ROOMS
from esc.reasoning.backend import PRIORS
from esc.reasoning.embedding import DEFAULT_PHRASINGS, PHRASINGS

BACKENDS = PRIORS  # the registered prior backends' names (a live collection)


@dataclass(frozen=True)
class ReasoningConfig:
    """Backend and candidates of the prior tables."""

    backend: str = param("embedding", "Prior backend (docs/extending.md adds one).",
                         choices=PRIORS)
    model: str = param("", "deberta: model folder or hub id; chat: model name; table: file; "
                       "embedding: model folder (empty: the bundled all-MiniLM-L6-v2).")
    control_of: str = param("embedding", "constant/shuffled: the prior backend whose scores "
                            "the control keeps (with model); esc eval sets its --prior.",
                            choices=PRIORS)
    object_candidates: tuple[str, ...] = param(MP3D_OBJECTS, "Objects to score (the goal "
                                               "itself is left out).")
    room_candidates: tuple[str, ...] = param(ROOMS, "Rooms to score.")
    device: str = param("auto", "deberta/embedding: torch device (auto = cuda if present).")
    local_files_only: bool = param(True, "deberta: never reach the hub (a hub id then "
                                   "resolves from the local cache only).")
    object_phrasing: str = param(DEFAULT_PHRASINGS["object"], "embedding: sentences for "
                                 "object-level reasoning (docs/reasoning.md).",
                                 choices=tuple(PHRASINGS))
    room_phrasing: str = param(DEFAULT_PHRASINGS["room"], "embedding: sentences for "
                               "room-level reasoning.", choices=tuple(PHRASINGS))
    embedding_centred: bool = param(True, "embedding: subtract each candidate's mean "
                                    "similarity over the object prompt's categories.")
    chat_base_url: str = param("https://api.openai.com/v1", "chat: OpenAI-compatible base URL "
                               "(vLLM: http://localhost:8000/v1, Ollama: "
                               "http://localhost:11434/v1).")
    chat_api_key_env: str = param("OPENAI_API_KEY", "chat: environment variable holding the "
                                  "API key (never logged or recorded).")
    chat_timeout_s: float = param(30.0, "chat: timeout of one request.", unit="s", min=0.1,
                                  max=600.0)
    chat_retries: int = param(2, "chat: retries after a failed or unparsable answer.", min=0,
                              max=10)
    use_cache: bool = param(True, "Serve and store tables in the on-disk cache.")
    cache_dir: str = param("", "Cache folder (empty: $ESC_CACHE_DIR or ~/.cache/esc/priors).")
