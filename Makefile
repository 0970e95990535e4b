# All set-up happens here: `make run` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: run test bench clean twins digest

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# Prefer the light CPU build of torch where this machine has it on disk; real users keep torch>=2.2.
	-$(PY) -m pip install -q "torch==2.13.0"
	$(PY) -m pip install -q -e ".[test]"
	touch $(STAMP)

# MALLOC_ARENA_MAX=2: one malloc arena per script thread made the server's memory swing and creep
# with several live sessions (bench/app.py); two keep it bounded.
# `oddit warmup` fills Numba's on-disk cache once (about a minute on a fresh machine, a second after).
# serve.py is `streamlit run app.py` with the dashboard's warm-up started with the server.
run: $(STAMP)
	$(VENV)/bin/oddit warmup
	MALLOC_ARENA_MAX=2 $(PY) serve.py --server.address 127.0.0.1

test: $(STAMP)
	$(VENV)/bin/oddit warmup
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/simulate.py --out bench/results/simulate.json
	$(PY) bench/twin.py --out bench/results/twin.json
	$(PY) bench/paper_profile.py --out bench/results/paper_profile.json
	$(PY) bench/reproduce.py --small
	$(PY) bench/reproduce.py
	$(PY) bench/reproduce.py --detectors oddit,dtm-r,dtm-e,reactive,oddit-norm,oddit-norm+pos,position-check --out bench/results/reproduce-scorers.json
	$(PY) bench/reproduce.py --detectors oddit-norm+pos --modes causal --report-detector oddit-norm+pos --out bench/results/reproduce-guarded.json
	$(PY) bench/reproduce.py --profile standard --detectors \
	  oddit,oddit-norm+pos,oddit+hold,oddit-norm+pos+hold,oddit+steer,oddit-norm+steer,oddit+steer+hold,oddit-norm+steer+hold \
	  --modes causal --report-detector oddit-norm+pos+hold --out bench/results/reproduce-standard.json
	$(PY) bench/app.py --out bench/results/app.json
	$(PY) bench/alarms.py --out bench/results/alarms.json
	$(PY) bench/startup.py --out bench/results/startup.json
	$(PY) bench/score_memory.py --out bench/results/score_memory.json
	$(PY) bench/plan.py --out bench/results/plan.json
	$(PY) bench/plan_positions.py --out bench/results/plan_positions.json
	$(PY) bench/hold.py --out bench/results/hold.json
	$(PY) bench/steering.py --out bench/results/steering.json
	$(PY) bench/scorers.py --out bench/results/scorers.json
	$(PY) bench/scorers.py --twins mariner-zigzag-standard container-zigzag-standard remus100-zigzag-standard \
	  npsauv-waypoint-standard otter-waypoint-standard remus100-waypoint-standard --out bench/results/scorers-standard.json
	$(PY) bench/studio.py --out bench/results/studio.json
	$(PY) bench/ensemble.py --out bench/results/ensemble.json
	$(PY) bench/current_unobserved.py --out bench/results/current_unobserved.json
	$(PY) bench/train_controls.py --out bench/results/train_controls.json
	$(PY) bench/learned_controls.py --out bench/results/learned_controls.json

# Behaviour digest (SHA-256 of simulated CSVs, scores and small fits for fixed seeds): a refactor that must not
# change behaviour leaves bench/results/digest.json as it is; `make digest` says which entries differ.
digest: $(STAMP)
	$(PY) bench/digest.py --out bench/results/digest.new.json --compare bench/results/digest.json

clean:
	rm -rf $(VENV) .pytest_cache reports/e2e

# The shipped default twins (quick profile, fixed seeds); about 2-4 min each on 2 cores.
# The *-waypoint-unobserved twins of the vessels that see a current have no Vc input (RQ3's second variant).
UNOBSERVED := remus100 otter
# Twins with a searched standard profile (oddit tune; oddit/twin/standard_profiles.json) that beat quick on
# validation are shipped beside the quick ones as <twin>-standard. Mariner waypoint's recorded profile is not:
# under other training seeds it is no better than quick (bench/tune_seeds.py, docs/twin.md).
STANDARD := mariner-zigzag container-zigzag remus100-zigzag npsauv-waypoint otter-waypoint remus100-waypoint
TWINS := mariner-waypoint mariner-zigzag container-zigzag remus100-waypoint remus100-zigzag npsauv-waypoint otter-waypoint
twins: $(STAMP)
	for tw in $(TWINS); do \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile quick --seed 0 --out data/twins/$$tw || exit 1; \
	done
	for v in $(UNOBSERVED); do \
	  $(VENV)/bin/oddit train --vessel $$v --maneuver waypoint --current unobserved --profile quick --seed 0 \
	    --out data/twins/$$v-waypoint-unobserved || exit 1; \
	done
	for tw in $(STANDARD); do \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile standard --seed 0 \
	    --out data/twins/$$tw-standard || exit 1; \
	done
	$(VENV)/bin/oddit twins --fit-thresholds
