# All set-up happens here: `make run` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: run test bench clean twins twins-realistic digest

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

# The tests run in one worker process per core (pytest-xdist), a test file to a worker (its fixtures are built
# once), each worker on one thread: torch, BLAS and Numba threads of two workers on two cores slowed the suite
# down (14.5 min against 13.7 serial on the 2-core dev machine; 9.9 min with one thread each).
TEST_THREADS := OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 NUMBA_NUM_THREADS=1

test: $(STAMP)
	$(VENV)/bin/oddit warmup
	$(TEST_THREADS) $(PY) -m pytest -q -n auto --dist loadfile

# Benchmarks run as modules from the checkout (python -m bench.NAME); one-off studies are in bench/studies/
# (bench/studies/README.md), not here.  Detector lists are the registry's groups (oddit detectors).
bench: $(STAMP)
	$(PY) -m bench.simulate --out bench/results/simulate.json
	$(PY) -m bench.twin --out bench/results/twin.json
	$(PY) -m bench.paper_profile --out bench/results/paper_profile.json
	$(PY) -m bench.reproduce --small
	$(PY) -m bench.reproduce
	$(PY) -m bench.reproduce --detectors paper,candidates,checks --out bench/results/reproduce-scorers.json
	$(PY) -m bench.reproduce --profile standard --detectors paper,candidates --modes causal \
	  --out bench/results/reproduce-standard.json
	$(PY) -m bench.app --out bench/results/app.json
	$(PY) -m bench.alarms --out bench/results/alarms.json
	$(PY) -m bench.startup --out bench/results/startup.json
	$(PY) -m bench.score_memory --out bench/results/score_memory.json
	$(PY) -m bench.scorers --out bench/results/scorers.json
	$(PY) -m bench.scorers --twins $(addsuffix -standard,$(STANDARD)) --out bench/results/scorers-standard.json
	$(PY) -m bench.studio --out bench/results/studio.json
	$(PY) -m bench.check_residuals --out bench/results/check_residuals.json

# Behaviour digest (SHA-256 of simulated CSVs, scores and small fits for fixed seeds): a refactor that must not
# change behaviour leaves bench/results/digest.json as it is; `make digest` says which entries differ.
digest: $(STAMP)
	$(PY) -m bench.digest --out bench/results/digest.new.json --compare bench/results/digest.json

clean:
	rm -rf $(VENV) .pytest_cache reports/e2e

# The shipped twins (fixed seeds), each folder named <vessel>-<manoeuvre>[-unobserved]-<profile>: quick ones about
# 2-4 min each on 2 cores; then every twin's calibration (its decisions on the validation missions and its
# recommended detector, `oddit calibrate`).  The vessel+manoeuvre name (otter-waypoint) stands for the
# installed twin validation ranks best.  The *-waypoint-unobserved twins of the vessels that see a current
# have no Vc input (RQ3's second variant).
UNOBSERVED := remus100 otter
# Twins with a searched standard profile (oddit tune; oddit/twin/standard_profiles.json) that beat quick on
# validation are shipped beside the quick ones as <twin>-standard. Mariner waypoint's recorded profile is not:
# under other training seeds it is no better than quick (bench/studies/tune_seeds.py, docs/twin.md).
STANDARD := mariner-zigzag container-zigzag remus100-zigzag npsauv-waypoint otter-waypoint remus100-waypoint
TWINS := mariner-waypoint mariner-zigzag container-zigzag remus100-waypoint remus100-zigzag npsauv-waypoint otter-waypoint
# Quick twins of the realistic world (oddit.sim.instruments; the app's world), named <twin>-quick-realistic, one per
# vessel and manoeuvre and the unobserved-current variants, heading-invariant (the quick profile's heading =
# relative); each trains in 5-15 min and calibrates in 7-30 min on 2 cores (the times in docs/twin.md), on twice the
# plan's normal validation missions (missions.CALIBRATION_SCALE; refitting only the calibrated decisions and the
# recommendation took 4-17 min a twin on 2 cores shared with other jobs, 2026-12-25).
# The paper world's twins (make twins) keep the paper's absolute heading: they reproduce the paper's tables.
# The quick profile reads an observed current in the vessel's axes (u_c, v_c; docs/twin.md); these read Vc alone:
# the Otter's and Remus 100's waypoint twins, whose body-axes twins validation ranked lower (2026-12-25), and the
# NPS AUV's, not trained with them yet.
REALISTIC := $(TWINS)
REALISTIC_UNOBSERVED := $(UNOBSERVED)
REALISTIC_SPEED_CURRENT := otter-waypoint remus100-waypoint npsauv-waypoint
# Realistic twins trained with their searched standard profile too, where validation says it pays (the container's
# zigzag: recommended 99.05 -> 99.17 %, the paper's ODDIT 90.7 -> 96.3 %; the Mariner's: 99.27 -> 99.28 %, 92.1 -> 97.9 %;
# docs/evaluation.md), <twin>-standard-realistic.  Not the Mariner's waypoint twin: its standard profile did not beat
# quick under other training seeds (bench.studies.tune_seeds); nor Remus 100's zigzag: 100 % on validation already.
REALISTIC_STANDARD := container-zigzag mariner-zigzag
twins-realistic: $(STAMP)
	for tw in $(REALISTIC); do \
	  case " $(REALISTIC_SPEED_CURRENT) " in *" $$tw "*) axes=speed;; *) axes=body;; esac; \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile quick --seed 0 --world realistic \
	    --current-axes $$axes --no-calibrate --out data/twins/$$tw-quick-realistic || exit 1; \
	  $(VENV)/bin/oddit calibrate --twin data/twins/$$tw-quick-realistic || exit 1; \
	done
	for v in $(REALISTIC_UNOBSERVED); do \
	  $(VENV)/bin/oddit train --vessel $$v --maneuver waypoint --current unobserved --profile quick --seed 0 \
	    --world realistic --no-calibrate --out data/twins/$$v-waypoint-unobserved-quick-realistic || exit 1; \
	  $(VENV)/bin/oddit calibrate --twin data/twins/$$v-waypoint-unobserved-quick-realistic || exit 1; \
	done
	for tw in $(REALISTIC_STANDARD); do \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile standard --seed 0 --world realistic \
	    --no-calibrate --out data/twins/$$tw-standard-realistic || exit 1; \
	  $(VENV)/bin/oddit calibrate --twin data/twins/$$tw-standard-realistic || exit 1; \
	done
twins: $(STAMP)
	for tw in $(TWINS); do \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile quick --seed 0 --heading absolute \
	    --no-calibrate --out data/twins/$$tw-quick || exit 1; \
	done
	for v in $(UNOBSERVED); do \
	  $(VENV)/bin/oddit train --vessel $$v --maneuver waypoint --current unobserved --profile quick --seed 0 \
	    --heading absolute --no-calibrate --out data/twins/$$v-waypoint-unobserved-quick || exit 1; \
	done
	for tw in $(STANDARD); do \
	  $(VENV)/bin/oddit train --vessel $${tw%-*} --maneuver $${tw#*-} --profile standard --seed 0 --heading absolute \
	    --no-calibrate --out data/twins/$$tw-standard || exit 1; \
	done
	$(VENV)/bin/oddit twins --fit-thresholds
