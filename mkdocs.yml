# The documentation site: `pip install -e ".[docs]" && mkdocs build --strict` (or `mkdocs serve`).
# Sources are docs/; the reference pages are generated from the code on every build and the
# documents kept beside what they describe are read from there (tools/mkdocs_hooks.py).
site_name: dct-hil
site_description: A hardware-in-the-loop test bench for dual-clutch transmission control units, over CAN
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: true

theme:
  name: material
  font: false   # the system's fonts: the site fetches nothing from the network (no Google Fonts)
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - search.highlight
    - search.suggest
    - content.code.copy
    - toc.follow

plugins:
  - search   # Material's built-in search: the index is built locally, nothing is fetched

hooks:
  - tools/mkdocs_hooks.py

markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details

# Everything a warning, so --strict fails on it: a page left out of the nav (a newcomer finds
# every page from the nav), a link to nothing, an anchor no heading makes.
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - How-tos:
      - Test your own TCU: howto/own-tcu.md
      - Your own DBC or ARXML: howto/own-dbc.md
      - Describe your TCU: howto/describe-tcu.md
      - Scenarios: howto/scenarios.md
      - Campaigns: howto/campaigns.md
      - Diagnostics (UDS): howto/diagnostics.md
      - FMUs (FMI): howto/fmi.md
      - Real hardware: howto/real-hardware.md
      - Docker and vcan: howto/docker.md
  - Reference:
      - Command line: reference/cli.md
      - Key index: reference/keys.md
      - Scenario format: reference/scenario-format.md
      - TCU interface: tcu-interface.md
      - TCU description: tcu-description.md
      - Campaign format: campaign-format.md
      - Lock-step protocol: lockstep-protocol.md
      - FMI: fmi.md
      - Plant options: plant-options.md
      - DTCs, DIDs, vocabulary: reference/diagnostics.md
      - "Matrix: VW MQB": matrices/mqb.md
      - "Matrix: Hyundai/Kia": matrices/hkmc.md
      - "Matrix: CAN FD, ARXML": matrices/fd-arxml.md
  - The paper's Table 3: paper-table3.md
  - Promises: promises.md
  - Performance:
      - Figures: performance.md
      - Benchmark outputs: reference/benchmark-outputs.md
  - How it is built: design.md
