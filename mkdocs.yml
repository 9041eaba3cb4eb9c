# hevsim's documentation site: `pip install -e ".[docs]" && mkdocs build --strict`
#
# Why MkDocs (material theme, mkdocstrings, markdown-exec) rather than Sphinx: the docs are
# already Markdown (docs/*.md, read on their own and run by tests/test_docs_commands.py), the
# docstrings are numpy-style with [units], which mkdocstrings-python renders as they are, and
# markdown-exec runs the tutorials' code blocks while the site builds, with no notebook kernel.
#
# No `nav:`: the navigation is the folder structure (files named so that they sort in reading
# order), so a new page appears without editing this file.
site_name: hevsim
site_description: Forward-looking dynamic simulation of hybrid electric vehicle powertrains
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - toc.follow

# a broken link, an unknown anchor or a missing page is a warning, and --strict fails on it
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
      # GitHub's heading ids, so that a link to an anchor works on GitHub and on the site alike
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
