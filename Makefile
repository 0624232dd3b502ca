# Two commands: `make demo` and `make test`. Both set up .venv on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3.10 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export NUMBA_CACHE_DIR := $(CURDIR)/.cache/numba
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: demo test bench bench-full lint setup clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

/usr/bin/chromium:
	apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium

demo: $(STAMP)
	$(BIN)/cerberus demo

test: $(STAMP) /usr/bin/chromium
	$(BIN)/python -m ruff check .
	$(BIN)/python -m pytest -q

# Every benchmark script in tests/bench/ (harness.py and report.py are not benchmarks).
BENCHES := $(filter-out tests/bench/harness.py tests/bench/report.py,$(sort $(wildcard tests/bench/*.py)))
# Shell: run every benchmark with the arguments $(1), all of them even when one fails (a goal NOT met exits 1),
# collecting the names of those that failed in $$failed.
run_benches = failed=""; for f in $(BENCHES); do echo "== $$f $(1)"; \
	$(BIN)/python $$f $(1) || failed="$$failed $$(basename $$f .py)"; done
# Shell: a summary line; fail when any failed.
bench_verdict = if [ -n "$$failed" ]; then echo "$(1): FAILED:$$failed"; exit 1; fi; echo "$(1): every bench passed"

# Quick runs, the goals a quick run can judge; then the format of every results file.
bench: $(STAMP)
	@$(call run_benches,--quick); \
	$(BIN)/python tests/bench/harness.py || failed="$$failed harness"; \
	$(call bench_verdict,make bench)

# Full runs (see tests/bench/RESULTS.md for how long each takes), then tests/bench/RESULTS.md from their results.
bench-full: $(STAMP)
	@rm -f tests/bench/results/*.json; \
	$(call run_benches,); \
	$(BIN)/python tests/bench/report.py || failed="$$failed report"; \
	$(call bench_verdict,make bench-full)

lint: $(STAMP)
	$(BIN)/python -m ruff check .

clean:
	rm -rf $(VENV) .cache .pytest_cache
