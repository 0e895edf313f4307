"""The house has one direction: settings and runfiles at the bottom, decks above them, postproc above
decks (it reads the parameters decks derives; decks never imports postproc), campaign on top; inside
postproc, its packages are layers (base, frames, storage, stats, pages) and campaign writes through the
storage alone; and the deck code is what the renderer imports."""

import ast
import subprocess
import sys
from pathlib import Path

from decks.provenance import deck_code

REPO = Path(__file__).resolve().parent.parent
PACKAGES = ("settings", "runfiles", "decks", "postproc", "campaign")
# package -> the project packages it may import
ALLOWED = {
    "settings": set(),
    "runfiles": set(),
    "decks": {"settings", "runfiles"},
    "postproc": {"settings", "runfiles", "decks"},
    "campaign": {"settings", "runfiles", "decks", "postproc"},
}


def package_imports(package: str) -> dict:
    """(file, imported project package) -> line, for every import in the package's files."""
    out = {}
    for path in sorted((REPO / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                tops = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops = [node.module.split(".")[0]]
            else:
                continue  # a relative import stays inside its package
            for top in tops:
                if top in PACKAGES and top != package:
                    out[(str(path.relative_to(REPO)), top)] = node.lineno
    return out


def test_imports_between_the_packages_run_one_way():
    wrong = [f"{f}:{line} imports {top}" for pkg in PACKAGES
             for (f, top), line in package_imports(pkg).items() if top not in ALLOWED[pkg]]
    assert not wrong, "imports against the layering:\n" + "\n".join(wrong)


def test_the_graph_of_the_packages_has_no_cycle():
    edges = {pkg: {top for (_, top) in package_imports(pkg)} for pkg in PACKAGES}
    for a in PACKAGES:
        for b in edges[a]:
            assert a not in edges.get(b, set()), f"{a} and {b} import each other"


# postproc's layers, lowest first: each may import the ones before it
POSTPROC_LAYERS = ("base", "frames", "storage", "stats", "pages")
# what campaign may take from postproc: the ledger it writes, and the paper's law its plan prices with
CAMPAIGN_TAKES = ("storage", "base")


def postproc_imports(folder: str) -> dict:
    """(file, postproc layer) -> line, for every import of a postproc layer in the files under folder;
    an import of a postproc module outside every layer is given as the layer '?'."""
    out = {}
    for path in sorted((REPO / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module] if node.module != "postproc" else [f"postproc.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level:
                names = []  # relative: inside the file's own package (checked: no layer uses them across)
            else:
                continue
            for name in names:
                parts = name.split(".")
                if parts[0] == "postproc":
                    layer = parts[1] if len(parts) > 1 and parts[1] in POSTPROC_LAYERS else "?"
                    out[(str(path.relative_to(REPO)), layer)] = node.lineno
    return out


def test_postprocs_layers_import_only_the_layers_below_them():
    wrong = []
    for i, layer in enumerate(POSTPROC_LAYERS):
        allowed = POSTPROC_LAYERS[: i + 1]
        wrong += [f"{f}:{line} ({layer}) imports postproc.{to}"
                  for (f, to), line in postproc_imports(f"postproc/{layer}").items() if to not in allowed]
    assert not wrong, "imports against postproc's layers:\n" + "\n".join(wrong)
    top = [p.name for p in (REPO / "postproc").glob("*.py") if p.name != "__init__.py"]
    assert not top, f"postproc/ holds modules outside its layers: {top}"


def test_relative_imports_stay_inside_their_package():
    """A relative import reaching out of its package would hide a layer crossing from the test above."""
    wrong = [f"{path.relative_to(REPO)}:{node.lineno}" for path in sorted((REPO / "postproc").rglob("*.py"))
             for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
             if isinstance(node, ast.ImportFrom) and node.level > 1]
    assert not wrong, "relative imports out of their package: " + ", ".join(wrong)


def test_the_campaign_writes_through_postprocs_storage_alone():
    wrong = [f"{f}:{line} imports postproc.{to}" for (f, to), line in postproc_imports("campaign").items()
             if to not in CAMPAIGN_TAKES]
    assert not wrong, "campaign imports more of postproc than the ledger it writes:\n" + "\n".join(wrong)


def test_the_deck_code_is_every_project_module_the_renderer_loads():
    """Loaded, not listed: importing decks.render in a fresh interpreter names the project's files
    it pulls in, and each of them is hashed into the render rule's code version."""
    probe = ("import sys, decks.render; from pathlib import Path; r = Path.cwd().resolve();"
             "print('\\n'.join(sorted(str(Path(m.__file__).resolve().relative_to(r)) for m in list(sys.modules.values())"
             " if getattr(m, '__file__', None) and Path(m.__file__).resolve().is_relative_to(r))))")
    loaded = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True,
                            check=True).stdout.split()
    code = set(deck_code())
    project = [f for f in loaded if f.split("/", 1)[0] in PACKAGES]  # not the libraries of a .venv inside it
    assert "decks/render.py" in project and "settings/config.py" in project
    missing = [f for f in project if f not in code and not f.endswith("__init__.py")]
    assert not missing, f"the renderer loads {missing}, which deck_code() does not hash"
    assert "decks/hysteresis.py" in code  # contact.j2 writes numbers decks/hysteresis.py computes


def test_production_never_imports_the_tests():
    """No module of the packages imports the test suite (tests, conftest, a test_ module or its helpers)."""
    helpers = {p.stem for p in (REPO / "tests").glob("*.py")}
    wrong = []
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                         [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
                wrong += [f"{path.relative_to(REPO)}:{node.lineno} imports {n}" for n in names
                          if n.split(".")[0] == "tests" or n.split(".")[0] in helpers]
    assert not wrong, "\n".join(wrong)
