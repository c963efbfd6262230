// MathJax 3 configuration of the site (mkdocs.yml loads this file, then MathJax itself).
//
// Two kinds of math reach the browser:
// * the Markdown pages' $...$ and $$...$$, which pymdownx.arithmatex (generic: true) turns into
//   <span class="arithmatex">\(...\)</span> and <div class="arithmatex">\[...\]</div>;
// * the notebooks' markdown cells, which mkdocs-jupyter (nbconvert) renders with their math left
//   as written, $...$ and $$...$$, inside <div class="... jp-RenderedMarkdown ...">.
// MathJax typesets only the elements TYPESET selects (so a "$" in prose, in code or in a
// notebook's output is left alone), with both kinds of delimiters; inside them it skips code and
// pre as usual. tests/slow/test_docs.py reads TYPESET from this file.
const TYPESET = [".arithmatex", ".jp-RenderedMarkdown"];

window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"], ["$", "$"]],
    displayMath: [["\\[", "\\]"], ["$$", "$$"]],
    processEscapes: true,
    processEnvironments: true,
  },
  startup: {
    elements: TYPESET,
  },
};

// Typeset again after a page change (mkdocs-material's instant navigation, when enabled).
if (typeof document$ !== "undefined") {
  document$.subscribe(() => {
    if (window.MathJax && MathJax.typesetPromise) {
      MathJax.startup.output.clearCache();
      MathJax.typesetClear();
      MathJax.texReset();
      MathJax.typesetPromise(TYPESET);
    }
  });
}
