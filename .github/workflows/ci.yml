# The same check as this project's own CI: .ci/run on a clean checkout (it builds .venv from
# environment.txt, then runs make lint, make test, make exercises, make stranger and make report).
name: ci
on:
  push:
  pull_request:
jobs:
  ci:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: bash .ci/run
