"""``python3 -m ilc sweep SPEC --out DIR [--workers N] [--scheduler ADDRESS]``:
the command line of the package (what ``ilc sweep`` runs)."""

import sys


def _main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: python3 -m ilc sweep SPEC --out DIR [--workers N] [--scheduler ADDRESS]")
        return 0 if argv else 1
    if argv[0] != "sweep":
        sys.stderr.write(f"ilc: error: unknown command '{argv[0]}'; available: sweep\n")
        return 1
    from ilc.sweep import main
    return main(argv[1:])


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
