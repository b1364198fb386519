"""The ``chat`` prior backend: the paper's ChatGPT variant (appendix "LLM Details").

The paper asks ChatGPT "Among P_r / P_o, can you give the scores of likelihood to find a Goal
Object inside / nearby?" and uses the scores it answers directly as ``IsCooccur``. This backend
sends that question (:data:`esc.reasoning.backend.CHAT_PROMPTS`) to any OpenAI-compatible
chat-completions endpoint, followed by a strict instruction to answer with one JSON object, and
parses the answer strictly.

Pointing it at a server (``model`` is the server's model name)::

    ChatBackend("gpt-4o-mini")                                     # OpenAI, key in $OPENAI_API_KEY
    ChatBackend("Qwen/Qwen2.5-7B-Instruct", base_url="http://localhost:8000/v1")     # vLLM
    ChatBackend("llama3.1", base_url="http://localhost:11434/v1")                    # Ollama

The API key comes from the environment variable named by ``api_key_env`` (``OPENAI_API_KEY``
by default), read at every call; it is sent as ``Authorization: Bearer <key>`` only when that
variable is set and non-empty, so local servers (vLLM, Ollama) need none. The key is never
stored on the backend, never logged, never part of a ``repr`` or of an error message, and never
recorded in a prior table: only the variable's *name* is kept.

Requests to a loopback host (``localhost``, ``127.0.0.0/8``, ``::1``) bypass any proxy set in
the environment; redirects are never followed (a redirect would forward the key to another
host).
"""

from __future__ import annotations

import http.client
import ipaddress
import json
import logging
import math
import os
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from esc.config import param
from esc.goals import MAX_GOAL_CHARS  # the graph's one goal rule
from esc.reasoning.backend import CHAT_PROMPTS, PRIORS, PriorError, check_kind, readable

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig

__all__ = ["MAX_GOAL_CHARS", "ChatBackend", "ChatSettings", "parse_scores"]

_log = logging.getLogger(__name__)

"""Longest goal accepted (characters, after :func:`readable`)."""

_SYSTEM = ("You are a commonsense assistant for a household robot. You answer with a single "
           "JSON object only, with no other text.")

_INSTRUCTION = ("Answer with only a JSON object mapping each of these exact names to a number "
                "between 0 and 1: {names}")

_MAX_BODY = 1 << 20  # bytes of a response read at most


class _ParseError(ValueError):
    """The answer did not contain a usable score for every candidate (retryable)."""


class _Retryable(Exception):  # noqa: N818 - a signal, not an error reported to callers
    """A transient failure (timeout, refused connection, 429, 5xx, bad answer): try again."""


class _NoRedirect(urllib.request.HTTPRedirectHandler):
    """Refuse redirects: urllib would resend the Authorization header to the new location."""

    def redirect_request(self, req: urllib.request.Request, fp: Any, code: int, msg: str,
                         headers: Any, newurl: str) -> None:
        return None


def _is_loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _one_line(text: str, limit: int = 160) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _names(candidates: Sequence[str]) -> list[str]:
    """Readable candidate names, duplicates removed, in first-seen order."""
    seen: dict[str, str] = {}
    for c in candidates:
        name = readable(c)
        seen.setdefault(name.lower(), name)
    return list(seen.values())


def _first_json_object(text: str) -> list[tuple[str, Any]]:
    """The first ``{...}`` in ``text`` that decodes as a JSON object, as its key/value pairs.

    Prose and Markdown fences around it are skipped. Pairs keep duplicate keys visible.
    """
    decoder = json.JSONDecoder(object_pairs_hook=list)
    start = text.find("{")
    while start >= 0:
        try:
            obj, _ = decoder.raw_decode(text, start)
        except json.JSONDecodeError:
            start = text.find("{", start + 1)
            continue
        # With object_pairs_hook=list a JSON object decodes to a list of pairs.
        return list(obj)
    raise _ParseError("no JSON object in the answer")


def _number(value: object) -> float | None:
    """``value`` as a finite float, or None for booleans, strings, null, nan, inf, lists..."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        number = float(value)
    except OverflowError:  # an integer too large for a float
        return None
    return number if math.isfinite(number) else None


def parse_scores(content: str, candidates: Sequence[str]) -> npt.NDArray[np.float64]:
    """Scores for ``candidates`` (in order) from a model's answer ``content``; strict.

    The first JSON object in ``content`` is used (a Markdown fence or prose around it is
    fine). Keys match candidates case-insensitively after :func:`readable`, so
    ``"Chest of Drawers"`` scores ``chest_of_drawers``. Keys that are no candidate are ignored,
    but every candidate needs a finite number (``true``/``false`` and strings are not numbers).
    Scores in [0, 1] are used as they are, as the paper does. If every candidate's score lies in
    [0, 100] and some exceed 1, the model answered in percent and all are divided by 100. Any
    other value out of range, a missing candidate or conflicting duplicate keys raise
    ``ValueError``.

    >>> parse_scores('Sure: ```json\\n{"Sink": 0.9, "bed": 0.1}\\n```', ["bed", "sink"]).tolist()
    [0.1, 0.9]
    >>> parse_scores('{"chest of drawers": 40, "sofa": 100}',
    ...              ["chest_of_drawers", "sofa"]).tolist()
    [0.4, 1.0]
    """
    pairs = _first_json_object(content)
    wanted = {readable(c).lower() for c in candidates}
    found: dict[str, float] = {}
    bad: list[str] = []
    for key, value in pairs:
        name = readable(key).lower() if isinstance(key, str) else ""
        if name not in wanted:
            continue  # an extra the model added: ignored
        number = _number(value)
        if number is None:
            bad.append(name)
            continue
        if name in found and found[name] != number:
            raise _ParseError(f"conflicting scores for {name}")
        found[name] = number
    if bad:
        raise _ParseError(f"non-numeric scores for {', '.join(sorted(set(bad)))}")
    order = [readable(c).lower() for c in candidates]
    missing = [n for n in dict.fromkeys(order) if n not in found]
    if missing:
        raise _ParseError(f"missing scores for {', '.join(missing)}")
    scores = np.array([found[n] for n in order], dtype=np.float64)
    if scores.size and float(scores.min()) >= 0.0 and 1.0 < float(scores.max()) <= 100.0:
        scores = scores / 100.0  # percentages
    out = [n for n, s in zip(order, scores, strict=True) if not 0.0 <= s <= 1.0]
    if out:
        raise _ParseError(f"scores out of [0, 1] for {', '.join(dict.fromkeys(out))}")
    return scores


def _content(body: bytes) -> str:
    """``choices[0].message.content`` of a chat-completions response body."""
    try:
        data = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise _ParseError("the response is not JSON") from None
    try:
        content = data["choices"][0]["message"]["content"]
    except (KeyError, IndexError, TypeError):
        raise _ParseError("the response has no choices[0].message.content") from None
    if isinstance(content, list):  # content parts, as some servers send
        content = "".join(p.get("text", "") for p in content if isinstance(p, dict))
    if not isinstance(content, str) or not content.strip():
        raise _ParseError("the answer is empty")
    return content


@dataclass(frozen=True)
class ChatSettings:
    """The ``chat`` backend's settings: reasoning_node's parameters ``chat.*`` (the model name
    is the shared ``model``)."""

    base_url: str = param("https://api.openai.com/v1", "OpenAI-compatible base URL (vLLM: "
                          "http://localhost:8000/v1, Ollama: http://localhost:11434/v1).")
    api_key_env: str = param("OPENAI_API_KEY", "Environment variable holding the API key "
                             "(never logged or recorded).")
    timeout_s: float = param(30.0, "Timeout of one request.", unit="s", min=0.1, max=600.0)
    retries: int = param(2, "Retries after a failed or unparsable answer.", min=0, max=10)


@PRIORS.register("chat", help="an OpenAI-compatible endpoint", config=ChatSettings)
class ChatBackend:
    """Prior scores from an OpenAI-compatible chat-completions endpoint (the paper's ChatGPT).

    :meth:`score` sends one request per call and retries a parse failure, a timeout, a refused
    or dropped connection, HTTP 429 and HTTP 5xx up to ``retries`` more times, waiting
    ``backoff_s * attempt`` between tries; any other HTTP 4xx (401 bad key, 404 unknown model)
    fails at once. Failures raise :class:`PriorError` with a one-line reason and nothing else
    happens: keeping the last good prior table is the caller's job.

    ``timeout_s`` bounds each socket operation (connect, each read), not a whole answer.
    """

    name = "chat"
    prompt_version = "chat-1"

    @classmethod
    def from_config(cls, config: ReasoningConfig, settings: ChatSettings) -> ChatBackend:
        """The backend of ``reasoning_node``'s parameters ``model`` (must be set) and
        ``chat.*``."""
        if not config.model:
            raise PriorError("backend chat needs the model parameter (e.g. gpt-4o-mini)")
        return cls(config.model, settings.base_url, settings.api_key_env,
                   settings.timeout_s, settings.retries)

    @classmethod
    def identity(cls, config: ReasoningConfig, settings: ChatSettings
                 ) -> tuple[str, str, str]:
        """(name, model, prompt version) of :meth:`from_config`, without building it."""
        return cls.name, f"{config.model} @ {settings.base_url}", cls.prompt_version

    def __init__(self, model: str, base_url: str = "https://api.openai.com/v1",
                 api_key_env: str = "OPENAI_API_KEY", timeout_s: float = 30.0,
                 retries: int = 2, temperature: float = 0.0, *, backoff_s: float = 0.2) -> None:
        if not model.strip():
            raise PriorError("chat prior: the model name is empty")
        url = base_url.strip().rstrip("/")
        parts = urllib.parse.urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise PriorError(f"chat prior: base URL {url!r} is not an http(s) URL")
        if parts.username is not None or parts.password is not None:
            raise PriorError("chat prior: credentials do not belong in the base URL; put the "
                             f"key in ${api_key_env}")
        if not api_key_env.strip():
            raise PriorError("chat prior: api_key_env names no environment variable")
        if not timeout_s > 0:
            raise PriorError(f"chat prior: timeout_s must be > 0, not {timeout_s}")
        if retries < 0:
            raise PriorError(f"chat prior: retries must be >= 0, not {retries}")
        if not 0.0 <= temperature <= 2.0:
            raise PriorError(f"chat prior: temperature must be in [0, 2], not {temperature}")
        if backoff_s < 0:
            raise PriorError(f"chat prior: backoff_s must be >= 0, not {backoff_s}")
        self.model = model.strip()
        self.base_url = url
        self.api_key_env = api_key_env.strip()
        self.timeout_s = float(timeout_s)
        self.retries = int(retries)
        self.temperature = float(temperature)
        self.backoff_s = float(backoff_s)
        handlers: list[urllib.request.BaseHandler] = [_NoRedirect()]
        if _is_loopback(parts.hostname):
            handlers.append(urllib.request.ProxyHandler({}))
        self._opener = urllib.request.build_opener(*handlers)

    def __repr__(self) -> str:
        return (f"ChatBackend(model={self.model!r}, base_url={self.base_url!r}, "
                f"api_key_env={self.api_key_env!r}, timeout_s={self.timeout_s}, "
                f"retries={self.retries}, temperature={self.temperature})")

    # -- prompt ---------------------------------------------------------------------------

    def messages(self, goal: str, candidates: Sequence[str], kind: str) -> list[dict[str, str]]:
        """The system and user messages asking for ``goal`` against ``candidates``."""
        names = _names(candidates)
        question = CHAT_PROMPTS[kind].format(candidates=", ".join(names), goal=readable(goal))
        instruction = _INSTRUCTION.format(names=json.dumps(names))
        return [{"role": "system", "content": _SYSTEM},
                {"role": "user", "content": f"{question} {instruction}"}]

    # -- scoring --------------------------------------------------------------------------

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """Scores in [0, 1] of ``goal`` against each candidate, in order.

        Raises :class:`PriorError` for an unknown kind, an empty or over-long goal, an empty
        candidate name, or when the endpoint gives no usable answer after all retries. An empty
        candidate list returns an empty array without a request.
        """
        check_kind(kind)
        if not readable(goal):
            raise PriorError("chat prior: the goal is empty")
        if len(readable(goal)) > MAX_GOAL_CHARS:
            raise PriorError(f"chat prior: the goal is longer than {MAX_GOAL_CHARS} characters")
        if any(not readable(c) for c in candidates):
            raise PriorError("chat prior: a candidate name is empty")
        if len(candidates) == 0:
            return np.zeros(0, dtype=np.float64)
        payload = json.dumps({"model": self.model,
                              "messages": self.messages(goal, candidates, kind),
                              "temperature": self.temperature}).encode("utf-8")
        attempts = self.retries + 1
        reason = ""
        for attempt in range(1, attempts + 1):
            if attempt > 1:
                time.sleep(self.backoff_s * (attempt - 1))
            try:
                return parse_scores(_content(self._post(payload)), candidates)
            except _Retryable as err:
                reason = self._scrub(str(err))
            except _ParseError as err:
                reason = self._scrub(f"answer could not be parsed: {err}")
            except PriorError as err:  # not worth retrying
                raise PriorError(self._scrub(f"chat prior failed: {err}")) from None
            _log.debug("chat prior attempt %d/%d failed: %s", attempt, attempts, reason)
        tries = "1 attempt" if attempts == 1 else f"{attempts} attempts"
        raise PriorError(f"chat prior failed after {tries}: {reason}")

    def _scrub(self, message: str) -> str:
        """``message`` on one line, with the API key (should it ever appear) masked."""
        key = os.environ.get(self.api_key_env, "").strip()
        if key:
            message = message.replace(key, "***")
        return _one_line(message, 300)

    def _post(self, payload: bytes) -> bytes:
        """POST ``payload`` to ``/chat/completions``; the response body.

        Raises :class:`_Retryable` for transient failures and :class:`PriorError` for the rest.
        """
        url = f"{self.base_url}/chat/completions"
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        key = os.environ.get(self.api_key_env, "").strip()
        if key:
            headers["Authorization"] = f"Bearer {key}"
        request = urllib.request.Request(url, data=payload, headers=headers, method="POST")
        try:
            with self._opener.open(request, timeout=self.timeout_s) as response:
                body: bytes = response.read(_MAX_BODY)
                return body
        except urllib.error.HTTPError as err:
            err.close()
            raise self._http_error(err, url, bool(key)) from None
        except urllib.error.URLError as err:
            raise self._connection_error(err.reason) from None
        except (TimeoutError, OSError, http.client.HTTPException) as err:
            raise self._connection_error(err) from None

    def _connection_error(self, reason: object) -> _Retryable:
        if isinstance(reason, TimeoutError):
            return _Retryable(f"endpoint {self.base_url} timed out after {self.timeout_s:g} s")
        if isinstance(reason, ConnectionRefusedError):
            return _Retryable(f"endpoint {self.base_url} refused the connection")
        if isinstance(reason, ConnectionError | http.client.HTTPException):
            return _Retryable(f"endpoint {self.base_url} dropped the connection")
        return _Retryable(f"endpoint {self.base_url} is unreachable: {_one_line(str(reason))}")

    def _http_error(self, err: urllib.error.HTTPError, url: str, keyed: bool
                    ) -> Exception:
        code = err.code
        where = f"HTTP {code} from {url}"
        if code == 429:
            return _Retryable(f"{where}: rate limited")
        if code >= 500:
            return _Retryable(f"{where}: server error")
        if code in (401, 403):
            if keyed:
                return PriorError(f"{where}: check the API key in ${self.api_key_env}")
            return PriorError(f"{where}: no API key; set ${self.api_key_env}")
        if 300 <= code < 400:
            return PriorError(f"{where}: redirects are not followed; fix the base URL")
        if code == 404:
            return PriorError(f"{where}: check the base URL and the model name {self.model!r}")
        return PriorError(f"{where}: the endpoint rejected the request")
