"""`kiwidrive ui`: the live web console.

An aiohttp server streams one drive's decoded telemetry to each page over a
WebSocket in batches (every BATCH_PERIOD_S) and takes the page's commands.
The bus reader (python-can's notifier thread) only appends to a list; each
client has a bounded queue that drops its oldest batch when the browser is
slow, and counts the drops, so a slow page never stalls the bus.

One client at a time holds the control lock; commands from the others are
refused. The holder's twist must be refreshed (the page resends it while the
stick is held): when it is not, or the holder's socket closes, the server
stops the motion stream and the drive's command timeout stops the robot.
"""

import asyncio
import concurrent.futures
import itertools
import json
import sys
import threading
from pathlib import Path

from aiohttp import WSMsgType, web

from . import protocol
from .errors import KiwidriveError

BATCH_PERIOD_S = 0.02  # 50 Hz to every page
CLIENT_QUEUE_BATCHES = 50  # one second of batches per client before the oldest is dropped
TWIST_HOLD_S = 1.0  # a moving twist not refreshed by the page for this long is no longer streamed
WEB_DIR = Path(__file__).resolve().parent.parent / "web"
TELEMETRY = ("Heartbeat", "WheelSpeeds", "MotorCurrents", "MotorVoltages", "EstimatedTwist", "OdometryPose",
             "BusTiming", "DiagnosticsInput", "DiagnosticsProtocol", "DiagnosticsBus")


class Client:
    def __init__(self, ws, number):
        self.ws = ws
        self.number = number
        self.queue = asyncio.Queue(CLIENT_QUEUE_BATCHES)
        self.dropped_batches = 0

    def offer(self, batch):
        if self.queue.full():
            self.queue.get_nowait()
            self.dropped_batches += 1
        self.queue.put_nowait(batch)


class Console:
    def __init__(self, network, drive):
        self.network = network
        self.drive = drive
        self.clients = {}
        self.holder = None  # the Client holding the control lock
        self.twist_refreshed_at = None
        self._pending = []
        self._pending_lock = threading.Lock()
        self._sequence = itertools.count()
        self._numbers = itertools.count(1)
        self._remove_listener = drive.on_frame(self._on_frame)
        # One library call at a time: parameter requests share the drive's one response slot.
        self._executor = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="kiwidrive-console")

    # --- bus side (notifier thread): never waits on a client
    def _on_frame(self, frame):
        if frame.name in TELEMETRY:
            with self._pending_lock:
                self._pending.append((next(self._sequence), frame.timestamp, frame.name, frame.values))

    def _take_pending(self):
        with self._pending_lock:
            frames, self._pending = self._pending, []
        return frames

    # --- batching
    def _status(self):
        telemetry = self.drive.telemetry
        commanded = self.drive.commanded
        return {
            "state": telemetry.state, "mode": telemetry.mode, "faults": telemetry.faults,
            "commanded": None if commanded is None else {"message": commanded[0], "values": commanded[1]},
            "bus_load": self.network.bus_load(), "frames_received": self.network.frames_received,
            "frames_undecodable": self.network.frames_undecodable, "counters": telemetry.counters,
            "clients": len(self.clients), "locked": self.holder is not None,
        }

    async def batcher(self):
        loop = asyncio.get_running_loop()
        while True:
            started = loop.time()
            frames = self._take_pending()
            if self.holder is not None and self.twist_refreshed_at is not None \
                    and started - self.twist_refreshed_at > TWIST_HOLD_S:
                self.twist_refreshed_at = None
                self.drive.stop_commanding()
            if self.clients:
                status = self._status()
                for client in list(self.clients.values()):
                    client.offer({"type": "batch", "frames": frames, "status": status,
                                  "you_hold_lock": client is self.holder,
                                  "dropped_batches": client.dropped_batches})
            await asyncio.sleep(max(0.0, BATCH_PERIOD_S - (loop.time() - started)))

    async def _sender(self, client):
        while True:
            batch = await client.queue.get()
            await client.ws.send_str(json.dumps(batch))

    # --- commands
    def _run_command(self, name, args):
        drive = self.drive
        if name == "twist":
            values = [float(args[k]) for k in ("xi_dot_m_s", "eta_dot_m_s", "omega_rad_s")]
            if any(values) or drive.commanded is not None:
                drive.twist(*values)
            return None
        simple = {"enable": lambda: drive.enable(args.get("mode", "twist")), "disable": drive.disable,
                  "quick_stop": drive.quick_stop, "emergency_stop": drive.emergency_stop,
                  "fault_reset": drive.fault_reset, "param_save": drive.params.save,
                  "param_restore": drive.params.restore_defaults}
        if name in simple:
            if name in ("disable", "quick_stop", "emergency_stop"):
                self.twist_refreshed_at = None
            simple[name]()
            return None
        if name == "param_write":
            return drive.params.write(args["name"], args["value"])
        raise KiwidriveError(f"unknown command {name!r}")

    def _parameters(self):
        values = self.drive.params.dump()
        return [dict(entry, value=values[entry["name"]]) for entry in protocol.PARAMETERS]

    async def _handle(self, client, request):
        loop = asyncio.get_running_loop()
        name, args = request.get("cmd"), request.get("args", {})
        if name == "lock":
            if self.holder is None or self.holder is client:
                self.holder = client
                return None
            raise KiwidriveError(f"client {self.holder.number} holds the control lock")
        if name == "unlock":
            if self.holder is client:
                self._release()
            return None
        if name == "params":
            return await loop.run_in_executor(self._executor, self._parameters)
        if self.holder is not client:
            raise KiwidriveError("take the control lock first (another client may hold it)")
        if name == "twist":
            # A zero twist holds the drive still while enabled; only a moving one must be refreshed.
            moving = any(float(args.get(k, 0.0)) for k in ("xi_dot_m_s", "eta_dot_m_s", "omega_rad_s"))
            self.twist_refreshed_at = loop.time() if moving else None
        return await loop.run_in_executor(self._executor, self._run_command, name, args)

    async def _answer(self, client, request):
        reply = {"type": "reply", "id": request.get("id"), "cmd": request.get("cmd")}
        try:
            reply.update(ok=True, result=await self._handle(client, request))
        except (KiwidriveError, KeyError, ValueError, TypeError) as error:
            reply.update(ok=False, error=str(error))
        except Exception as error:  # reported to the page and here; the socket stays up
            print(f"kiwidrive ui: {request.get('cmd')}: {error!r}", file=sys.stderr)
            reply.update(ok=False, error=f"{type(error).__name__}: {error}")
        client.offer(reply)

    def _release(self):
        self.holder = None
        self.twist_refreshed_at = None
        self.drive.stop_commanding()

    async def websocket(self, request):
        ws = web.WebSocketResponse(heartbeat=5.0)
        await ws.prepare(request)
        client = Client(ws, next(self._numbers))
        self.clients[client.number] = client
        sender = asyncio.create_task(self._sender(client))
        try:
            await ws.send_str(json.dumps({"type": "hello", "client": client.number, "node_id": self.drive.node_id,
                                          "parameters": protocol.PARAMETERS, "faults": protocol.FAULT_BITS}))
            async for message in ws:
                if message.type != WSMsgType.TEXT:
                    continue
                # Each request on its own: a parameter dump must not hold up a twist.
                asyncio.create_task(self._answer(client, json.loads(message.data)))
        finally:
            sender.cancel()
            del self.clients[client.number]
            if self.holder is client:
                self._release()
        return ws

    def close(self):
        self._remove_listener()
        self._executor.shutdown(wait=False)


def make_app(console, web_dir=WEB_DIR):
    app = web.Application()

    async def index(_request):
        return web.FileResponse(web_dir / "index.html")

    async def start_batcher(app_):
        app_["batcher"] = asyncio.create_task(console.batcher())

    async def stop_batcher(app_):
        app_["batcher"].cancel()

    app.router.add_get("/", index)
    app.router.add_get("/ws", console.websocket)
    app.router.add_static("/static/", web_dir / "static")
    app.router.add_static("/vendor/uplot/", web_dir / "node_modules" / "uplot" / "dist")
    app.on_startup.append(start_batcher)
    app.on_cleanup.append(stop_batcher)
    return app


def serve(network, drive, host="127.0.0.1", port=8080, ready=None):
    """Runs the console until interrupted; ready(url) is called once it listens."""
    if not (WEB_DIR / "node_modules" / "uplot" / "dist").is_dir():
        raise KiwidriveError(f"the console's npm packages are missing in {WEB_DIR}: run scripts/setup "
                             f"(or `npm install` there)")
    console = Console(network, drive)
    app = make_app(console)

    async def run():
        runner = web.AppRunner(app)
        await runner.setup()
        site = web.TCPSite(runner, host, port)
        await site.start()
        bound = runner.addresses[0][1] if runner.addresses else port
        url = f"http://{host}:{bound}/"
        if ready:
            ready(url)
        try:
            await asyncio.Event().wait()
        finally:
            await runner.cleanup()
            console.close()

    asyncio.run(run())
