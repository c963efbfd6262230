"""Rewrites citations of the old, out-of-repository "SPEC n" into references that resolve inside
the repository: "docs/spec.md §n" in code and docstrings. (One-off migration tool, kept for
contributors who rebase older branches: python3 tools/cite_spec.py FILE...)"""

from __future__ import annotations

import re
import sys

RULES = [
    (re.compile(r"\(SPEC 7 of the reliability issue\)"), "(docs/reliability.md)"),
    (re.compile(r"\bthe SPEC stops\b"), "the specification (docs/spec.md) stops"),
    (re.compile(r"\bSPEC sections\b"), "docs/spec.md sections"),
    (re.compile(r"\bSPEC (\d+(?:\.\d+)?)\s*-\s*(\d+(?:\.\d+)?)\b"), r"docs/spec.md §\1-\2"),
    (re.compile(r"\bSPEC (\d+(?:\.\d+)?)\b"), r"docs/spec.md §\1"),
]


def _anchor(section: str) -> str:
    return "s" + section.replace(".", "-")


def rewrite_markdown(text: str, spec_link: str) -> str:
    """In Markdown pages: "SPEC n" becomes a link to the section of docs/spec.md."""
    text = re.sub(
        r"\bSPEC\.md\b(?: \(shared with this project\))?",
        f"[the model specification]({spec_link})",
        text,
    )

    def section_range(m: re.Match) -> str:
        return f"[§{m.group(1)}-{m.group(2)}]({spec_link}#{_anchor(m.group(1))})"

    def section(m: re.Match) -> str:
        return f"[§{m.group(1)}]({spec_link}#{_anchor(m.group(1))})"

    text = re.sub(r"\bSPEC (\d+(?:\.\d+)?)\s*-\s*(\d+(?:\.\d+)?)\b", section_range, text)
    text = re.sub(r"\bSPEC (\d+(?:\.\d+)?)\b", section, text)
    text = re.sub(r"\bSPEC\b(?! ?\d)", f"[the specification]({spec_link})", text)
    return text


def rewrite(text: str) -> str:
    for pattern, replacement in RULES:
        text = pattern.sub(replacement, text)
    return text


def main(paths: list[str]) -> int:
    import os

    for path in paths:
        with open(path, encoding="utf-8") as f:
            old = f.read()
        if path.endswith(".md"):
            spec = os.path.relpath("docs/spec.md", os.path.dirname(path) or ".")
            if spec.startswith("docs/") is False and os.path.dirname(path).startswith("docs"):
                spec = os.path.relpath("docs/spec.md", os.path.dirname(path))
            new = rewrite_markdown(old, spec)
        else:
            new = rewrite(old)
        if new != old:
            with open(path, "w", encoding="utf-8") as f:
                f.write(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
