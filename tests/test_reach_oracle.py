"""scripts/reach_oracle.py: a lookahead with a perfect model reaches the targets."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/ is not installed
from scripts import reach_oracle  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize("rule", reach_oracle.RULES)
def test_each_rule_reaches_the_target(rule):
    # A random agent is inside on about 5% of the steps and earns about 0.14 (docs/notebook/experiments.md).
    reward, inside = reach_oracle.run(rule, 0, 800, 10.0, 40)
    assert inside > 0.3 and reward > 0.4


def test_an_unknown_rule_is_refused():
    with pytest.raises(ValueError, match="rule is 'greedy', expected one of"):
        reach_oracle.run("greedy", 0, 10, 10.0, 40)
