"""MkDocs hooks (``hooks:`` in mkdocs.yml): the pages generated from the code join the site, the
documents kept elsewhere in the repository are read from where they are, and links are made to
work on the site as they work on a checkout.

Links in a page are written relative to the page's place in the repository (docs/X.md,
scenarios/README.md, ...), so they work on a checkout too.  :func:`on_page_markdown`
resolves each one there: a file that is a site page becomes a link to that page, a file that is
not (a .py, a .yaml, a DBC) becomes its repository path in code type, so ``--strict`` still
fails on a link to something that does not exist.  No plugin, nothing fetched.
"""

from __future__ import annotations

import posixpath
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import docs_site  # noqa: E402

_LINK = re.compile(r"(!?)\[([^\]\n]*)\]\(([^)\s]+)\)")
_FENCE = re.compile(r"^(```|~~~)", re.MULTILINE)

# site path -> the repository path its links are relative to
_REPO_OF: dict[str, str] = {}
# repository path -> site path
_SITE_OF: dict[str, str] = {}


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    _REPO_OF.clear()
    _SITE_OF.clear()
    for f in files:
        if f.src_uri.endswith(".md"):
            _REPO_OF[f.src_uri] = f"docs/{f.src_uri}"
            _SITE_OF[f"docs/{f.src_uri}"] = f.src_uri
    pages = docs_site.generated_pages()
    for uri, text in pages.items():
        files.append(File.generated(config, uri, content=text))
        _REPO_OF[uri] = f"docs/{uri}"
    for repo_path, uri in docs_site.EXTERNAL_PAGES.items():
        source = ROOT / repo_path
        if source.is_file():
            files.append(File.generated(config, uri, abs_src_path=str(source)))
            _REPO_OF[uri] = repo_path
            _SITE_OF[repo_path] = uri
    _SITE_OF["README.md"] = "index.md"
    return files


def _rewrite(page_uri: str, link: re.Match[str]) -> str:
    bang, text, target = link.groups()
    if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
        return link.group(0)
    path, _, anchor = target.partition("#")
    repo_here = _REPO_OF.get(page_uri, f"docs/{page_uri}")
    if not path:
        return link.group(0)
    repo_path = posixpath.normpath(posixpath.join(posixpath.dirname(repo_here), path))
    if repo_path in _SITE_OF:
        site = _SITE_OF[repo_path]
    elif repo_path.startswith("docs/"):
        site = repo_path[len("docs/"):]  # an image or another file of docs/: served as is
    elif (ROOT / repo_path).exists():
        shown = f"`{repo_path}`"
        return shown if text.strip("`") == repo_path else f"{text} ({shown})"
    else:
        site = repo_path  # leave it to MkDocs, which reports a link to nothing
    rel = posixpath.relpath(site, posixpath.dirname(page_uri) or ".")
    return f"{bang}[{text}]({rel}{'#' + anchor if anchor else ''})"


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    uri = page.file.src_uri
    parts = _FENCE.split(markdown)
    # rewrite outside fenced code only: split keeps the fence markers at odd positions
    out, fenced = [], False
    for piece in parts:
        if piece in ("```", "~~~"):
            fenced = not fenced
            out.append(piece)
        elif fenced:
            out.append(piece)
        else:
            out.append(_LINK.sub(lambda m: _rewrite(uri, m), piece))
    return "".join(out)
