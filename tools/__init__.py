"""The tools beside the scenes: render, report, stability suite, formulation table, results page
and grid references (``tisph <tool>``, ``python -m tisph.tools.<tool>``; docs/architecture.md)."""
