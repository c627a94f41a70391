"""Study 1 (paper 5.2–5.4) with the default and the paper configuration, beside the paper's
Table 2. Part of ``make bench-learning``; the section is written to
``benchmarks/study1.md`` and included at the end of ``benchmarks/learning.md``.

It reads two analysed sweeps, which ``make bench-learning`` makes first:
``sins sweep experiments/study1.yaml --out out/study1-default`` and
``sins sweep experiments/study1-paper.yaml --out out/study1-paper``, each followed by
``sins analyze``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from sins.analysis.synthetic import PAPER_TABLE2
from sins.fileio import atomic_write_text
from sins.paper import paper

ROOT = Path(__file__).resolve().parent.parent
TERMS = (
    ("Intercept", "β0"),
    ("experience", "β_E"),
    ("max_cases", "β_C"),
    ("max_case_size", "β_S"),
    ("experience^2", "β_EE"),
    ("max_cases^2", "β_CC"),
    ("max_case_size^2", "β_SS"),
    ("max_cases:experience", "β_CE"),
    ("max_case_size:experience", "β_SE"),
    ("max_cases:max_case_size", "β_CS"),
)
PAPER_R2 = float(paper()["study1"]["r2"])
PAPER_SIGMA = float(paper()["study1"]["sigma"])


def _load(out: Path) -> tuple[pd.DataFrame, dict[str, float]]:
    report = out / "report"
    coef = pd.read_csv(report / "coefficients.csv").set_index("term")
    summary = json.loads((report / "report.json").read_text())["summary"]
    return coef, summary


def _cell(coef: pd.DataFrame, term: str) -> str:
    if term not in coef.index:
        return "—"
    row = coef.loc[term]
    star = "" if row["p"] < 0.05 else " (n.s.)"
    return f"{row['coef']:+.2f} ± {1.96 * row['se']:.2f}{star}"


def _effect(coef: pd.DataFrame, name: str) -> str:
    """What more cases did to ``name``'s times, read off its β_C and p-value."""
    row = coef.loc["max_cases"]
    if row["p"] >= 0.05:
        return f"in {name} they make no difference ({row['coef']:+.2f}, n.s.)"
    way = "slower" if row["coef"] > 0 else "faster"
    return f"in {name} they make it {way} ({row['coef']:+.2f})"


def section(default: Path, paper: Path) -> str:
    cd, sd = _load(default)
    cp, sp = _load(paper)
    lines = [
        "## Study 1 beside the paper's Table 2",
        "",
        "`experiments/study1.yaml` (default configuration) and `experiments/study1-paper.yaml` "
        "(the paper's rules): max cases C ∈ {10, 20, 40, 80} × max case size S ∈ {5, 10, 15, "
        "20}, 5 learners × 30 trials per cell on `worlds/clutter15.yaml`, the full second-order "
        "model on the 480 per-cell medians (standardised factors, paper Eq. 1), "
        "`sins analyze`. Coefficients in seconds per standard deviation, ± the 95 % "
        "half-width; (n.s.): p ≥ 0.05.",
        "",
        "| term | paper (Table 2) | default | paper configuration |",
        "|---|---|---|---|",
    ]
    for term, label in TERMS:
        lines.append(
            f"| {label} (`{term}`) | {PAPER_TABLE2[term]:+.2f} | {_cell(cd, term)} | "
            f"{_cell(cp, term)} |"
        )
    lines += [
        f"| R² | {PAPER_R2:.1f} % | {100 * sd['r2']:.1f} % | {100 * sp['r2']:.1f} % |",
        f"| σ̂ (s) | {PAPER_SIGMA:.3f} | {sd['sigma']:.3f} | {sp['sigma']:.3f} |",
        "",
        "**The sign of β_C.** In the paper more cases made SINS faster (β_C = −5.79); here "
        f"they do not: {_effect(cd, 'the default')}; "
        f"{_effect(cp, 'the paper configuration')}. On these 15 % worlds one setting of the "
        "gains suits nearly "
        "every place (hand rules that switch gains by situation did no better than the tuned "
        "fixed gains), so more cases buy no better situation-specific gains, while they split"
        " the same experience over more cases (each is explored and corrected less often) and"
        " make the gains switch more between cases. `benchmarks/variants.md` shows the same "
        "from the other side: one case (`learner.max_cases: 1`) learns faster and ends faster"
        " than 20. The paper's Denning robot and worlds evidently offered situations whose "
        "best gains differ; ours, by their construction (1 m gaps, no traps narrower than the"
        " robot), mostly do not.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--default", type=Path, default=ROOT / "out" / "study1-default")
    parser.add_argument("--paper", type=Path, default=ROOT / "out" / "study1-paper")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "study1.md")
    args = parser.parse_args()
    text = section(args.default, args.paper)
    atomic_write_text(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
