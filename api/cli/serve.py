"""`credalmap serve`: run the REST service (FastAPI on uvicorn)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "serve",
        help="run the REST service",
        description="Serve the ontology, classification, maps and queries over HTTP. "
        "Writes need 'Authorization: Bearer <token>': the token comes from "
        "$CREDALMAP_TOKEN, --token-file, or is generated into <data>/write-token.",
    )
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default: %(default)s)")
    parser.add_argument("--port", type=int, default=8000, help="port (default: %(default)s)")
    parser.add_argument("--data", type=Path, default=None, metavar="DIR",
                        help="data directory (default: $CREDALMAP_DATA or ./var/credalmap)")
    parser.add_argument("--token-file", type=Path, default=None, metavar="FILE",
                        help="file holding the write token (mode 0600)")
    parser.add_argument("--no-sample", action="store_true",
                        help="do not load the bundled sample tour as map 'sample'")
    parser.add_argument("--watch-interval", type=float, default=1.0, metavar="SECONDS",
                        help="how often the ontology file is checked for edits (default: 1)")
    parser.add_argument("--log-level", default="info",
                        choices=["critical", "error", "warning", "info", "debug"])
    parser.add_argument("--access-log", action="store_true",
                        help="log every request (costs about 15%% of the query throughput)")
    parser.add_argument("--rate-limit", type=int, default=None, metavar="N",
                        help="at most N requests per minute per client address without the "
                             "write token (429 with Retry-After beyond); default: off")
    parser.add_argument("--limit", action="append", default=[], metavar="NAME=VALUE",
                        help="override a limit of what one request may cost (repeatable), "
                             "e.g. max_grounding_nodes=20000; the names: docs/service.md, "
                             "Limits")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import logging
    import sqlite3

    import uvicorn

    from api.service.settings import Settings
    from api.web.app import create_app

    logging.basicConfig(level=args.log_level.upper(),
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    settings = dataclasses.replace(Settings(), load_sample=not args.no_sample,
                                   watch_interval=args.watch_interval)
    if args.data is not None:
        settings = dataclasses.replace(settings, data_dir=args.data)
    if args.token_file is not None:
        settings = dataclasses.replace(settings, token_file=args.token_file)
    assignments = list(args.limit)
    if args.rate_limit is not None:
        assignments.append(f"max_requests_per_minute={args.rate_limit}")
    try:
        settings = dataclasses.replace(settings,
                                       limits=settings.limits.overridden(assignments))
    except ValueError as error:
        print(f"credalmap serve: --limit {error}", file=sys.stderr)
        return 2
    try:
        app = create_app(settings)
    except (OSError, sqlite3.Error) as error:  # data dir, token file or database unusable
        print(f"credalmap serve: {error}", file=sys.stderr)
        return 1
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level,
                access_log=args.access_log)
    return 0
