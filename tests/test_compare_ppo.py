"""scripts/compare_ppo.py: each table goes to its own section of docs/benchmarks.md, replaced on a rerun."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/ is not installed
from scripts import compare_ppo  # noqa: E402
from testbed import benchdoc  # noqa: E402


def test_a_table_has_one_section_by_what_it_holds_and_a_rerun_replaces_it(tmp_path):
    becca = [{"agent": "becca"}]
    peers = [{"agent": "random"}, {"agent": "ppo"}]
    assert compare_ppo.doc_section(becca, 20_000) == ("becca-20k", "BECCA at 20,000 steps")
    assert compare_ppo.doc_section(peers, 100_000) == ("peers-100k", "The peers at 100,000 steps")
    assert compare_ppo.doc_section(becca + peers, 2_500)[0] == "beside-2500"
    doc = tmp_path / "benchmarks.md"
    for value in ("first", "second"):
        section, title = compare_ppo.doc_section(becca, 20_000)
        benchdoc.update_section(section, f"## {title}\n\n{value}", doc=doc)
    text = doc.read_text()
    assert text.count("<!-- BEGIN becca-20k -->") == 1 and text.count("## BECCA at 20,000") == 1
    assert "second" in text and "first" not in text
    assert " at commit " in text or " at no git commit " in text
