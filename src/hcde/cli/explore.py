"""``hcde explore``: the explorer in the browser, served on the loopback interface."""

from __future__ import annotations

import sys

from hcde.cli import COMMANDS, common
from hcde.explore import Explorer, ExplorerServer


def register(sub) -> None:
    p = sub.add_parser(
        "explore", help=COMMANDS["explore"],
        description="Serve a local web page (on 127.0.0.1 only) with sliders for the "
                    "ring radius, thickness, prestretch and material set of each membrane, the "
                    "rest apex height, voltage and punch, the two membranes' shapes, the "
                    "voltage-stroke branch with the maximum voltage, the verdict and the "
                    "failure margins, and a button that saves the design as a design file "
                    "(GET /api/design), and open it in the browser. "
                    "GET /api/solve takes the loads of hcde solve and design-file keys as "
                    "query keys (e.g. /api/solve?voltage=2.5%20kV&prestretch=4.2) and answers "
                    "with exactly the JSON of hcde solve --json. For a design with viscous "
                    "branches (e.g. material = \"vhb4910-hossain2012\") it also plots the "
                    "creep of the current voltage step; GET /api/creep answers with the JSON "
                    "of hcde creep --json. Stop it with Ctrl-C.")
    common.add_design_argument(p)
    p.add_argument("--port", type=common.limited("port"), default=8765,
                   help="port on 127.0.0.1 (default 8765; 0 picks a free one)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--verbose", action="store_true", help="log every request on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    design = common.load_design_arg(args)
    common.flush_notes(show=True)  # the server runs until interrupted: notes come now
    explorer = Explorer(design, design_path=args.design)
    explorer.actuator_for(design).value.max_voltage()  # compile and trace before the first page
    server = ExplorerServer(explorer, args.port, quiet=not args.verbose)
    print(f"hcde explore: serving {design.name} at {server.url} (Ctrl-C to stop)", flush=True)
    if not args.no_browser:
        # lazy: only --open uses the browser
        import webbrowser

        try:
            webbrowser.open(server.url)
        except Exception as exc:  # no browser: the address above is enough
            print(f"hcde explore: could not open a browser ({exc}); open {server.url}",
                  file=sys.stderr)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("hcde explore: stopped", file=sys.stderr)
    finally:
        server.server_close()
    return 0
