# luxlint as a pre-commit hook (https://pre-commit.com). In a project's
# .pre-commit-config.yaml:
#
#   - repo: <this repository>
#     rev: <tag or commit>
#     hooks:
#       - id: luxlint
#         args: [--format, concise]   # optional; any `luxlint check` option
#
# pre-commit builds luxlint with `cargo install` the first time (language: rust).
- id: luxlint
  name: luxlint
  description: Lint OpenUSD lighting (UsdLux) layers.
  entry: luxlint check
  language: rust
  files: \.(usda|usd)$
  types: [file]
  require_serial: false
  minimum_pre_commit_version: "3.0.0"
