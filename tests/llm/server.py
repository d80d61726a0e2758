"""A scripted OpenAI-compatible chat server on 127.0.0.1, for the LLM engine's tests.

Each test gives it a script: a function from the request body to a :class:`Reply` (or a
plain string, the answer's text). It serves ``POST /v1/chat/completions`` as OpenAI's
API does, with ``usage`` counts, and records every request it receives.
:class:`Faithful` is a script that answers every micobot prompt correctly, from the
question's input, the way a good model would.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from micobot.agent import Agent
from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import OfflineParser, Parse
from micobot.llm.prompts import prompt_id, read_input
from micobot.program.metaplanner import Context, OfflineMetaPlanner
from micobot.task import Task


@dataclass(frozen=True)
class Reply:
    """What the server does with one request."""

    text: str = ""
    status: int = 200
    delay_s: float = 0.0  # wait this long first (past the client's timeout: a hang)
    drop: bool = False  # close the connection without answering
    headers: tuple[tuple[str, str], ...] = ()
    raw: str | None = None  # send this body as it is, instead of a chat completion
    content_type: str = "application/json"


Script = Callable[[dict[str, Any]], "Reply | str"]


@dataclass
class Server:
    """A running server: its address, the requests it got, and its script."""

    script: Script
    port: int = 0
    requests: list[dict[str, Any]] = field(default_factory=list)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def prompts(self) -> list[str]:
        """The prompt id of each request received."""
        return [prompt_id(r["messages"]) for r in self.requests]


@contextmanager
def serve(script: Script) -> Iterator[Server]:
    """Serve ``script`` on a free port of 127.0.0.1 until the block ends."""
    server = Server(script)

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, format: str, *args: Any) -> None:
            pass

        def setup(self) -> None:
            super().setup()
            # headers and body go out as two writes: without this, Nagle's algorithm and
            # the client's delayed ACK add 40 ms to every answer
            self.connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

        def do_POST(self) -> None:
            length = int(self.headers.get("Content-Length", "0"))
            body = json.loads(self.rfile.read(length) or b"{}")
            server.requests.append(body)
            reply = server.script(body)
            if isinstance(reply, str):
                reply = Reply(reply)
            if reply.delay_s:
                time.sleep(reply.delay_s)
            if reply.drop:
                self.close_connection = True
                self.connection.close()
                return
            payload: dict[str, Any]
            if reply.status != 200:
                payload = {"error": {"message": f"scripted {reply.status}", "type": "test"}}
            else:
                words = len(reply.text.split())
                payload = {
                    "id": "chatcmpl-test",
                    "object": "chat.completion",
                    "created": 0,
                    "model": body.get("model", "test"),
                    "choices": [
                        {
                            "index": 0,
                            "message": {"role": "assistant", "content": reply.text},
                            "finish_reason": "stop",
                        }
                    ],
                    "usage": {
                        "prompt_tokens": 10,
                        "completion_tokens": words,
                        "total_tokens": 10 + words,
                    },
                }
            data = json.dumps(payload).encode() if reply.raw is None else reply.raw.encode()
            try:
                self.send_response(reply.status)
                self.send_header("Content-Type", reply.content_type)
                self.send_header("Content-Length", str(len(data)))
                for name, value in reply.headers:
                    self.send_header(name, value)
                self.end_headers()
                self.wfile.write(data)
            except (BrokenPipeError, ConnectionResetError):
                pass  # the client gave up (its timeout) first

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    httpd.daemon_threads = True
    server.port = httpd.server_address[1]
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        httpd.shutdown()
        httpd.server_close()


def last_input(body: dict[str, Any]) -> dict[str, Any]:
    return read_input(body["messages"][-1]["content"])


class Faithful:
    """Answers every micobot prompt as a careful model would, from the question's input.

    Understanding and code are the offline engine's (so an episode through it behaves
    like an offline one); words are plain sentences; p_H is the acceptance share with a
    Beta(1, 1) prior; the allocator gives the robot every step it succeeds at more often
    than not.
    """

    def __init__(self, task: Task) -> None:
        self.task = task
        self.parser = OfflineParser(task)

    def __call__(self, body: dict[str, Any]) -> str:
        kind = prompt_id(body["messages"])
        data = last_input(body)
        answer = getattr(self, kind)(data)
        return answer if isinstance(answer, str) else json.dumps(answer)

    def understand(self, data: dict[str, Any]) -> Any:
        heard = self.parser.parse(
            data["utterance"],
            pending=[p - 1 for p in data["pending"]],
            next_step=data["next_step"] - 1,
        )
        return {k: v for k, v in heard.to_json().items() if k != "sentiment"}

    def metaplanner(self, data: dict[str, Any]) -> str:
        heard = data["heard"]
        parse = None
        if heard is not None:
            parse = Parse(
                HumanAct(heard["act"]),
                tuple(s - 1 for s in heard["robot_steps"]),
                tuple(s - 1 for s in heard["human_steps"]),
            )
        proposal = data["proposal"]
        pair = None
        if proposal is not None:
            pair = (
                tuple(s - 1 for s in proposal["robot"]),
                tuple(s - 1 for s in proposal["human"]),
            )
        pending = tuple(s - 1 for s in data["pending"])
        program = OfflineMetaPlanner().write(Context(self.task, parse, pending, pair))
        return f"```python\n# allocation\n{program.allocation}```"

    def speak(self, data: dict[str, Any]) -> Any:
        act, robot, human = data["act"], data["robot_steps"], data["human_steps"]
        lines = {
            "ask_for_human_help": f"Could you {human}?",
            "explain_incapability": f"I cannot {human}. Could you do it?",
            "propose_split": f"How about I {robot}, and you {human}?",
            "respond_accept": f"Sure, I will {robot}.",
            "respond_reject": f"Sorry, I cannot {human}.",
            "respond_thanks": "Thank you!",
        }
        return {"say": lines[act]}

    def helpfulness(self, data: dict[str, Any]) -> Any:
        answers = [s["act"] for s in data["said"] if s["answered_request"]]
        yes, no = answers.count("accept"), answers.count("reject")
        return {"p_help": (1 + yes) / (2 + yes + no)}

    def human(self, data: dict[str, Any]) -> Any:
        steps, robot = data["steps"], data["robot_part"]
        lines = {
            "opening": "Hi robot, let's get started.",
            "accept": f"Sure, I will {steps}.",
            "reject": f"No, I am busy. I will not {steps}.",
            "volunteer": f"Let me {steps}.",
            "request_robot": f"Could you {robot}?",
            "propose_split": f"You {robot} and I will {steps}.",
            "inform": "Hey, that did not work.",
            "smalltalk": "Thanks, looks good.",
        }
        return {"say": lines[data["decision"]]}

    def allocate(self, data: dict[str, Any]) -> Any:
        letters = [
            Agent.ROBOT.value if s["robot_success"] > 0.5 else Agent.HUMAN.value
            for s in data["steps"]
        ]
        return {"allocation": "".join(letters)}

    def costs(self, data: dict[str, Any]) -> Any:
        return {"seconds": [4.0 + s["step"] for s in data["steps"]]}
