"""Running the CLI in-process for tests: exit status, stdout and stderr."""

from sleigh.cli import main


def run(argv, capsys):
    try:
        rc = main(list(argv))
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err
