"""``crowdplan --version`` prints the installed version and exits 0."""

from __future__ import annotations

import pytest

from crowdplan.cli.main import main
from crowdplan.provenance import crowdplan_version


def test_version_flag(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"crowdplan {crowdplan_version()}"
