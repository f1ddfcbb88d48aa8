site_name: robust-ascent
site_description: Robust optimum ascent trajectories of a satellite launch vehicle under uncertainty
docs_dir: docs
site_dir: site
exclude_docs: |
  results/
nav:
  - Home: index.md
  - Python API: api.md
  - The model: model.md
  - Extending: extending.md
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: info
    anchors: info
    absolute_links: info
    unrecognized_links: info
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
