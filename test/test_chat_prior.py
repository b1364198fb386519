"""The ``chat`` prior backend against a real local chat-completions server (no mocks)."""

from __future__ import annotations

import json
import re
import socket
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import numpy as np
import pytest

from esc.reasoning.backend import CHAT_PROMPTS, PriorError
from esc.reasoning.chat import ChatBackend, parse_scores

FAKE_KEY = "sk-test-FAKE-0123456789abcdef"
KEY_ENV = "ESC_TEST_CHAT_API_KEY"


@dataclass
class Reply:
    """One scripted behaviour of the server."""

    content: str | None = None  # the assistant's answer, wrapped in a chat-completions body
    status: int = 200
    raw: bytes | None = None  # a body sent as it is instead
    sleep_s: float = 0.0  # wait before answering


@dataclass
class Seen:
    """One request the server received."""

    path: str
    headers: dict[str, str]
    body: dict[str, Any]


@dataclass
class ChatServer:
    """A chat-completions server answering from a queue of :class:`Reply`."""

    url: str
    replies: list[Reply] = field(default_factory=list)
    seen: list[Seen] = field(default_factory=list)
    stop: threading.Event = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def script(self, *replies: Reply | str) -> None:
        with self.lock:
            self.replies.extend(Reply(content=r) if isinstance(r, str) else r for r in replies)

    def next_reply(self) -> Reply:
        with self.lock:
            if self.replies:
                return self.replies.pop(0)
        return Reply(status=500, raw=b'{"error": "no scripted reply left"}')

    @property
    def user_prompt(self) -> str:
        content: str = self.seen[-1].body["messages"][1]["content"]
        return content


def _completion(content: str) -> bytes:
    return json.dumps({"id": "cmpl-1", "object": "chat.completion", "model": "m",
                       "choices": [{"index": 0, "finish_reason": "stop",
                                    "message": {"role": "assistant", "content": content}}]
                       }).encode()


@pytest.fixture
def server() -> Iterator[ChatServer]:
    state: ChatServer

    class Handler(BaseHTTPRequestHandler):
        def do_POST(self) -> None:
            length = int(self.headers.get("Content-Length", "0"))
            raw = self.rfile.read(length)
            state.seen.append(Seen(self.path, {k.lower(): v for k, v in self.headers.items()},
                                   json.loads(raw)))
            reply = state.next_reply()
            if reply.sleep_s and state.stop.wait(reply.sleep_s):
                return
            body = reply.raw if reply.raw is not None else _completion(reply.content or "")
            try:
                self.send_response(reply.status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
            except OSError:  # the client gave up (timeout test)
                pass

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
            pass

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    httpd.daemon_threads = True
    state = ChatServer(url=f"http://127.0.0.1:{httpd.server_address[1]}/v1")
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05},
                              daemon=True)
    thread.start()
    yield state
    state.stop.set()
    httpd.shutdown()
    httpd.server_close()
    thread.join(5)


@pytest.fixture(autouse=True)
def _no_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(KEY_ENV, raising=False)


def backend(server: ChatServer, **kw: Any) -> ChatBackend:
    kw.setdefault("backoff_s", 0.01)
    kw.setdefault("timeout_s", 2.0)
    return ChatBackend("test-model", base_url=server.url, api_key_env=KEY_ENV, **kw)


ROOMS = ["bathroom", "living_room", "bedroom"]


def test_good_answer_scores_in_order(server: ChatServer) -> None:
    server.script('{"Bedroom": 0.1, "LIVING ROOM": 0.25, "bathroom": 0.9}')
    scores = backend(server).score("toilet", ROOMS, "room")
    assert scores.dtype == np.float64
    assert scores.tolist() == [0.9, 0.25, 0.1]
    (req,) = server.seen
    assert req.path == "/v1/chat/completions"
    assert req.headers["content-type"] == "application/json"
    assert req.body["model"] == "test-model"
    assert req.body["temperature"] == 0.0
    assert [m["role"] for m in req.body["messages"]] == ["system", "user"]
    assert "JSON" in req.body["messages"][0]["content"]


def test_fenced_answer_with_prose(server: ChatServer) -> None:
    server.script('Here are the scores you asked for:\n```json\n{"chest of drawers": 0.7,\n'
                  ' "Sofa": 0.2, "bed": 1}\n```\nHope this helps {smile}.')
    scores = backend(server).score("clothes", ["bed", "chest_of_drawers", "sofa"], "object")
    assert scores.tolist() == [1.0, 0.7, 0.2]


def test_percentages(server: ChatServer) -> None:
    server.script('{"bathroom": 90, "living room": 5, "bedroom": 0}')
    assert backend(server).score("toilet", ROOMS, "room").tolist() == [0.9, 0.05, 0.0]


def test_extra_keys_ignored(server: ChatServer) -> None:
    server.script('{"bathroom": 0.9, "garage": "no idea", "living room": 0.2, "bedroom": 0.3}')
    assert backend(server).score("toilet", ROOMS, "room").tolist() == [0.9, 0.2, 0.3]


@pytest.mark.parametrize(("kind", "word"), [("object", "nearby"), ("room", "inside")])
def test_prompt_is_the_papers(server: ChatServer, kind: str, word: str) -> None:
    candidates = ["chest_of_drawers", "tv_monitor", "sink"]
    server.script('{"chest of drawers": 0.5, "tv monitor": 0.5, "sink": 0.5}')
    backend(server).score("potted_plant", candidates, kind)
    prompt = server.user_prompt
    assert prompt.startswith(CHAT_PROMPTS[kind].format(
        candidates="chest of drawers, tv monitor, sink", goal="potted plant"))
    assert "can you give the scores of likelihood to find a potted plant" in prompt
    assert word in prompt
    for name in ("chest of drawers", "tv monitor", "sink"):
        assert prompt.count(name) >= 2  # in the question and in the output instruction
    assert '["chest of drawers", "tv monitor", "sink"]' in prompt


def test_authorization_header_when_key_set(server: ChatServer,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KEY_ENV, FAKE_KEY)
    chat = backend(server)
    server.script('{"bathroom": 1, "living room": 0, "bedroom": 0}')
    chat.score("toilet", ROOMS, "room")
    assert server.seen[-1].headers["authorization"] == f"Bearer {FAKE_KEY}"
    assert FAKE_KEY not in repr(chat)
    assert FAKE_KEY not in str(vars(chat))
    assert KEY_ENV in repr(chat)


@pytest.mark.parametrize("value", [None, "", "   "])
def test_no_authorization_header_without_key(server: ChatServer,
                                             monkeypatch: pytest.MonkeyPatch,
                                             value: str | None) -> None:
    if value is not None:
        monkeypatch.setenv(KEY_ENV, value)
    server.script('{"bathroom": 1, "living room": 0, "bedroom": 0}')
    backend(server).score("toilet", ROOMS, "room")
    assert "authorization" not in server.seen[-1].headers


MALFORMED = {
    "not json": Reply(content="The toilet is most likely in the bathroom."),
    "missing candidate": Reply(content='{"bathroom": 0.9, "bedroom": 0.1}'),
    "string value": Reply(content='{"bathroom": "high", "living room": 0.2, "bedroom": 0.1}'),
    "negative value": Reply(content='{"bathroom": 0.9, "living room": -0.2, "bedroom": 0.1}'),
    "over 100": Reply(content='{"bathroom": 150, "living room": 20, "bedroom": 10}'),
    "boolean value": Reply(content='{"bathroom": true, "living room": 0.2, "bedroom": 0.1}'),
    "nan value": Reply(content='{"bathroom": NaN, "living room": 0.2, "bedroom": 0.1}'),
    "empty choices": Reply(raw=b'{"choices": []}'),
    "null content": Reply(raw=b'{"choices": [{"message": {"content": null}}]}'),
    "body not json": Reply(raw=b"<html>oops</html>"),
    "http 500": Reply(status=500, raw=b'{"error": "overloaded"}'),
    "http 503": Reply(status=503, raw=b"{}"),
    "http 429": Reply(status=429, raw=b'{"error": "rate limit"}'),
}


@pytest.mark.parametrize("bad", list(MALFORMED), ids=list(MALFORMED))
def test_malformed_answer_is_retried(server: ChatServer, bad: str) -> None:
    server.script(MALFORMED[bad], '{"bathroom": 0.8, "living room": 0.3, "bedroom": 0.2}')
    scores = backend(server, retries=1).score("toilet", ROOMS, "room")
    assert scores.tolist() == [0.8, 0.3, 0.2]
    assert len(server.seen) == 2


def test_persistent_malformed_answer_fails(server: ChatServer) -> None:
    server.script(*["sure!"] * 2, '{"bathroom": 0.9, "bedroom": 0.1}')
    chat = ChatBackend("test-model", base_url=server.url, api_key_env=KEY_ENV)  # defaults
    with pytest.raises(PriorError, match="parse") as info:
        chat.score("toilet", ROOMS, "room")
    assert len(server.seen) == 3  # retries=2 more
    assert "missing scores for living room" in str(info.value)
    assert "\n" not in str(info.value)


def test_slow_answer_times_out(server: ChatServer) -> None:
    server.script(*[Reply(content='{"bathroom": 1}', sleep_s=3.0)] * 2)
    start = time.monotonic()
    with pytest.raises(PriorError, match=r"timed out after 0\.3 s"):
        backend(server, timeout_s=0.3, retries=1).score("toilet", ROOMS, "room")
    assert time.monotonic() - start < 1.5
    assert len(server.seen) == 2


def test_http_401_not_retried(server: ChatServer, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KEY_ENV, FAKE_KEY)
    server.script(*[Reply(status=401, raw=json.dumps(
        {"error": {"message": f"Incorrect API key provided: {FAKE_KEY}"}}).encode())] * 3)
    chat = backend(server, retries=2)
    with pytest.raises(PriorError) as info:
        chat.score("toilet", ROOMS, "room")
    assert len(server.seen) == 1
    message = str(info.value)
    assert "401" in message and f"${KEY_ENV}" in message
    assert FAKE_KEY not in message and FAKE_KEY not in repr(info.value)
    assert FAKE_KEY not in repr(chat)
    assert info.value.__cause__ is None


def test_http_404_not_retried(server: ChatServer) -> None:
    server.script(*[Reply(status=404, raw=b'{"error": "model not found"}')] * 3)
    with pytest.raises(PriorError, match=r"404.*test-model"):
        backend(server).score("toilet", ROOMS, "room")
    assert len(server.seen) == 1


def test_refused_connection() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}/v1"
    chat = ChatBackend("m", base_url=url, api_key_env=KEY_ENV, retries=1, backoff_s=0.01)
    with pytest.raises(PriorError, match=re.escape(f"endpoint {url} refused the connection")):
        chat.score("toilet", ROOMS, "room")


def test_empty_candidates_send_nothing(server: ChatServer) -> None:
    scores = backend(server).score("toilet", [], "room")
    assert scores.shape == (0,) and scores.dtype == np.float64
    assert server.seen == []


@pytest.mark.parametrize(("goal", "kind", "match"), [
    ("", "room", "empty"), ("   ", "object", "empty"), ("x" * 101, "room", "longer"),
    ("toilet", "house", "unknown kind"),
])
def test_bad_request_rejected_locally(server: ChatServer, goal: str, kind: str,
                                      match: str) -> None:
    with pytest.raises(PriorError, match=match):
        backend(server).score(goal, ROOMS, kind)
    assert server.seen == []


def test_backend_attributes(server: ChatServer) -> None:
    chat = backend(server)
    assert (chat.name, chat.model) == ("chat", "test-model")
    assert chat.prompt_version.startswith("chat-")
    with pytest.raises(PriorError):
        ChatBackend("m", base_url="file:///etc")
    with pytest.raises(PriorError, match="credentials"):
        ChatBackend("m", base_url="http://user:secret@localhost:8000/v1")


def test_parse_scores_rules() -> None:
    assert parse_scores('{"a": 0, "b": 1}', ["a", "b"]).tolist() == [0.0, 1.0]
    assert parse_scores('{"a": 1.5, "b": 1}', ["a", "b"]).tolist() == [0.015, 0.01]
    with pytest.raises(ValueError, match="conflicting"):
        parse_scores('{"a b": 0.1, "A_B": 0.2}', ["a_b"])
    with pytest.raises(ValueError, match="no JSON object"):
        parse_scores("[0.1, 0.2]", ["a", "b"])
