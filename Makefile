# hexagait: `make demo` and `make test` work on a fresh clone; both install first.
SHELL  := /bin/bash
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test test-serial test-slow demo throughput bench lint study ite-study ite-gap priors damage-study diagnosis-study diagnosis-learn robustness fidelity fidelity-ranking alpha-sweep clean \
  _test _test-serial _test-slow _demo _throughput _lint _study _ite-study _ite-gap _priors _damage-study _diagnosis-study _diagnosis-learn _robustness _fidelity \
  _fidelity-ranking _alpha-sweep

# Every target that runs the product goes through `hexagait timed`: it runs the target's steps
# (the `_`-prefixed twin) and records their wall time, CPU time, load and the machine's bench
# figure in docs/times.csv, and the README's table of make targets with them. No time is
# quoted anywhere else.
TIMED = $(BIN)/hexagait timed $@ -- $(MAKE) --no-print-directory _$@

install: $(STAMP)

# Re-install only when the project metadata changes (idempotent).
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev,dask,mujoco,ite,gym]'
	touch $(STAMP)

test: install
	$(TIMED)

_test:
	$(BIN)/python -m pytest -q -n auto --dist worksteal

# The same suite in one process: its time against `make test`'s is what the cores buy
# (both in docs/times.csv).
test-serial: install
	$(TIMED)

_test-serial:
	$(BIN)/python -m pytest -q -p no:xdist

# Opt-in: the long experiments behind the documented claims.
test-slow: install
	$(TIMED)

_test-slow:
	$(BIN)/python -m pytest -q -m slow

demo: install
	$(TIMED)

_demo:
	$(BIN)/hexagait adapt --leg 0 --seed 1 --out runs/demo

# SEARCH_SIM=fast (or NAME=VALUE): the study's, the damage study's and ite-study's searches
# (evolutions, maps) on those settings, every reported r_GP on the judge (docs/fidelity.md,
# "Search cheap, judge accurate"); use fresh output directories, a resume refuses other settings.
SEARCH := $(if $(SEARCH_SIM),--search-sim $(SEARCH_SIM))

# The whole study of the thesis and IT&E as a fourth method: first its behaviour map (5000
# episodes; resumable), then the study; --resume keeps finished runs (and a finished map), `rm -rf runs/study` starts
# afresh. Figures and Table 1 go to docs/figures.
study: install
	$(TIMED)

_study:
	$(BIN)/hexagait map --out runs/map --workers 2 --resume $(SEARCH)
	$(BIN)/hexagait experiment --out runs/study --resume --methods adapt,miguel,evolve,ite --replicates 5 \
	  --map runs/map/map.csv $(SEARCH)
	$(BIN)/hexagait plot runs/study --out docs/figures
	$(BIN)/hexagait adapt --leg 0 --seed 1 --out runs/study-demo --no-plot
	$(BIN)/hexagait render runs/study-demo/log.csv --start 1 --end 5 --out docs/figures/walk-leg-lost.gif
	$(BIN)/hexagait render runs/study-demo/log.csv --start -3 --out docs/figures/walk-adapted.gif

# IT&E at the anchors' scale (docs/ite.md "The IT&E study"): five CVT maps built on
# MuJoCo (seeds 0-4, 3500 episodes each: over 2000 elites) and one on PyBullet (seed 0: the
# engine gap); then on
# PyBullet the study of legs 0, 4, 2 and the two-leg S2-S4 (0+3, 0+5, 0+1) with every method
# (the rules + IT&E hybrid too), IT&E one run per map and scenario (five); IT&E from each engine's seed-0 map
# alone; a sample of each seed-0 map's elites re-walked on every scenario; the tables
# (docs/figures/ite-study/ite.md) and the study's figures. Every map and study resumes (--resume);
# `rm -rf runs/ite-study` starts afresh.
ITE_DIR  := runs/ite-study
ITE_MAP  := $(BIN)/hexagait map --genome rhythm --archive cvt --cells 4000 --initial 1000 \
  --evaluations 3500 --workers 2 --resume $(SEARCH)
ITE_LEGS := 0,4,2,0+3,0+5,0+1
ITE_MAPS := $(foreach s,0 1 2 3 4,--map $(ITE_DIR)/maps/mujoco-seed$(s))
ITE_FIGS := docs/figures/ite-study
ite-study: install
	$(TIMED)

_ite-study:
	for s in 0 1 2 3 4; do \
	  $(ITE_MAP) --engine mujoco --seed $$s --out $(ITE_DIR)/maps/mujoco-seed$$s || exit 1; done
	$(ITE_MAP) --engine pybullet --seed 0 --out $(ITE_DIR)/maps/pybullet-seed0
	$(BIN)/hexagait experiment --legs $(ITE_LEGS) --methods adapt,miguel,evolve,ite,ite+rules \
	  $(ITE_MAPS) \
	  --out $(ITE_DIR)/study --resume $(SEARCH)
	for m in mujoco pybullet; do \
	  $(BIN)/hexagait experiment --legs $(ITE_LEGS) --methods ite --runs 1 \
	    --map $(ITE_DIR)/maps/$$m-seed0 --out $(ITE_DIR)/gap-$$m --resume || exit 1; \
	  $(BIN)/hexagait rewalk --map $(ITE_DIR)/maps/$$m-seed0 --legs $(ITE_LEGS) --sample 300 \
	    --study $(ITE_DIR)/study --workers 2 --out $(ITE_DIR)/rewalk-$$m-seed0 || exit 1; done
	mkdir -p $(ITE_FIGS)
	$(BIN)/hexagait ite-report $(ITE_DIR)/study --out $(ITE_FIGS)/ite.md
	$(BIN)/hexagait ite-report $(ITE_DIR)/gap-mujoco --evolution $(ITE_DIR)/study \
	  --gap $(ITE_DIR)/gap-pybullet --out $(ITE_FIGS)/ite-gap.md
	$(BIN)/hexagait plot $(ITE_DIR)/study --out $(ITE_FIGS)

# The engine gap with replicates (docs/ite.md "The engine gap"); run it after `make ite-study`
# (it needs that run's maps and study): four more
# PyBullet maps (seeds 1-4), then IT&E once per map on the
# six scenarios from the five MuJoCo maps and from the five PyBullet maps, both adapting on
# PyBullet (--runs 5: run r on map r, one run per map, since the runs on one map are one
# result), and the two compared per scenario (A12, Mann-Whitney U, Holm).
ITE_PB_MAPS := $(foreach s,0 1 2 3 4,--map $(ITE_DIR)/maps/pybullet-seed$(s))
ite-gap: install
	$(TIMED)

_ite-gap:
	for s in 1 2 3 4; do \
	  $(ITE_MAP) --engine pybullet --seed $$s --out $(ITE_DIR)/maps/pybullet-seed$$s || exit 1; done
	$(BIN)/hexagait experiment --legs $(ITE_LEGS) --methods ite --runs 5 $(ITE_MAPS) \
	  --out $(ITE_DIR)/gap5-mujoco --resume
	$(BIN)/hexagait experiment --legs $(ITE_LEGS) --methods ite --runs 5 $(ITE_PB_MAPS) \
	  --out $(ITE_DIR)/gap5-pybullet --resume
	$(BIN)/hexagait ite-report $(ITE_DIR)/gap5-mujoco --evolution $(ITE_DIR)/study \
	  --gap $(ITE_DIR)/gap5-pybullet --out $(ITE_FIGS)/ite-gap5.md

# The prior set of `ite --priors` (docs/ite.md "Priors that know damage"): one CVT map per
# damage class (methods.ite.priors.prior_classes: each single leg lost, S2-S4 and their
# mirrors), each built on the damaged robot on the cheap search settings, then
# runs/priors/manifest.csv. Every map resumes (--resume); `rm -rf runs/priors` starts afresh.
PRIOR_DIR     := runs/priors
PRIOR_CLASSES := 0 1 2 3 4 5 0+3 1+2 0+5 1+4 0+1
PRIOR_MAP     := $(BIN)/hexagait map --genome rhythm --archive cvt --cells 2000 --initial 500 \
  --evaluations 3500 --workers 2 --resume --search-sim fast --no-plot
priors: install
	$(TIMED)

_priors:
	for c in $(PRIOR_CLASSES); do \
	  $(PRIOR_MAP) --leg $${c//+/ --leg } --out $(PRIOR_DIR)/leg$$c || exit 1; done
	$(BIN)/hexagait priors-manifest $(PRIOR_DIR)

# The diagnosis study (docs/diagnosis.md): lost legs and graded damage on the held-out legs
# 1, 5, 3 struck at seeded instants (10 seeds each), and over 10 minutes of intact walking on
# every ground (three reference gaits of 200 MCs each, and adapt --detect); finished cases are
# kept (`rm -rf runs/diagnosis-study` starts afresh). docs/diagnosis.md's table is this run's.
diagnosis-study: install
	$(TIMED)

_diagnosis-study:
	$(BIN)/hexagait diagnosis-study --out runs/diagnosis-study --lost-seeds 10 --graded-seeds 10 \
	  --intact-cycles 200 --delay-seeds 20 --e2e-seeds 30

# The diagnoser's shipped data (docs/diagnosis.md): the intact templates from the reference
# gaits, then the kinds' signatures from damages on the tuning legs 0, 4, 2.
diagnosis-learn: install
	$(TIMED)

_diagnosis-learn:
	$(BIN)/python -c "from hexagait.methods.diagnosis import templates as t; t.save(t.learn())"
	$(BIN)/python -c "from hexagait.methods.diagnosis import signatures as s; s.save(s.learn())"

# The severity study of graded leg damage (docs/damage.md): weakened, shortened and CF-locked
# legs 0, 4 and 2, each at its ladder's points, every method under both policies (keep, drop)
# and the rule method also under limp, with experiment's damage defaults (10 runs per point and policy, one 12-generation
# evolution). --resume keeps finished runs.
DAMAGE_LADDERS := $(foreach leg,0 4 2,--damage weak:$(leg)=1.0,0.8,0.6,0.4,0.2 \
  --damage short:$(leg)=1.0,0.75,0.5 --damage locked:$(leg).cf=0.0,0.3)
damage-study: install
	$(TIMED)

_damage-study:
	$(BIN)/hexagait experiment $(DAMAGE_LADDERS) --out runs/damage-study --resume $(SEARCH)
	$(BIN)/hexagait plot runs/damage-study --out docs/figures/damage

# Which of Table 1's findings survive other ground (friction; rough ground, slopes and steps,
# docs/terrain.md), body mass, a finer step and the thesis's reward normalisers: a reduced
# study per condition (10 runs, 8 generations), then the findings table against the full
# study (docs/robustness.md). A condition is NAME:SETTING, split at its first ':' (a
# setting's value may hold more).
ROBUST := $(BIN)/hexagait experiment --runs 10 --generations 8 --resume
CONDITIONS := friction-0.6:ground_friction=0.6 friction-1.5:ground_friction=1.5 \
  mass-0.8:model.body_mass=0.736 mass-1.2:model.body_mass=1.104 step-2.5ms:physics_dt=0.0025 \
  rough-1cm:terrain=rough:0.01 rough-2cm:terrain=rough:0.02 \
  uphill-5deg:terrain=slope:5 downhill-5deg:terrain=slope:-5 \
  uphill-10deg:terrain=slope:10 downhill-10deg:terrain=slope:-10 \
  steps-1.5cm:terrain=steps:0.015@0.2
robustness: install
	$(TIMED)

_robustness:
	$(ROBUST) --out runs/robustness/baseline
	for c in $(CONDITIONS); do \
	  $(ROBUST) --out runs/robustness/$${c%%:*} --sim $${c#*:} || exit 1; done
	$(ROBUST) --out runs/robustness/thesis-weights --weights thesis
	$(BIN)/hexagait findings runs/robustness/baseline $(foreach c,$(CONDITIONS),\
	  runs/robustness/$(firstword $(subst :, ,$(c)))) runs/robustness/thesis-weights \
	  --out runs/robustness/findings.md

# The convergence study of the physics settings (docs/fidelity.md).
fidelity: install
	$(TIMED)

_fidelity:
	$(BIN)/hexagait fidelity --out runs/fidelity

# Whether a search setting ranks gaits as the judges do (docs/fidelity.md, "Search cheap,
# judge accurate"): 200 random rhythms in three groups on five settings.
fidelity-ranking: install
	$(TIMED)

_fidelity-ranking:
	$(BIN)/hexagait fidelity --ranking --workers 2 --out runs/fidelity-ranking

# The competitor's sensitivity to its feedback weight alpha (docs/results.md): every fixed
# alpha and the learned one with both learners, seeds 0-9, intact and legs 0, 4, 2 lost, with
# the direct drive and (legs 0, 4, 2) the primitives drive. Writes runs/alpha-sweep/.
ALPHAS := 0,0.01,0.02,0.03,0.05,0.1,0.3
SWEEP  := $(BIN)/hexagait miguel --fixed-alpha $(ALPHAS) --seeds 0-9 --learner rescaled --learner original
alpha-sweep: install
	$(TIMED)

_alpha-sweep:
	$(SWEEP) --drive direct --out runs/alpha-sweep/intact-direct
	for leg in 0 4 2; do \
	  $(SWEEP) --leg $$leg --drive direct --out runs/alpha-sweep/leg$$leg-direct || exit 1; \
	  $(SWEEP) --leg $$leg --drive primitives --out runs/alpha-sweep/leg$$leg-primitives || exit 1; \
	done
	$(BIN)/python -c "import json, sys; from hexagait.checks.alpha_sweep import sweep_markdown; \
	print(sweep_markdown(json.load(open(f))['summary'] for f in sys.argv[1:]))" \
	  runs/alpha-sweep/{intact,leg0,leg4,leg2}-direct/sweep.json \
	  runs/alpha-sweep/leg{0,4,2}-primitives/sweep.json | tee runs/alpha-sweep/table.md

# Episodes per second per engine and path, and the loop's overhead (`hexagait throughput`).
throughput: install
	$(TIMED)

_throughput:
	$(BIN)/hexagait throughput

# The short name of `throughput`.
bench: throughput

lint: install
	$(TIMED)

_lint:
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy hexagait

clean:
	rm -rf $(VENV) runs .pytest_cache
