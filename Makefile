# sgnav: `make install` once (creates .venv), then `make train`, `make eval`, `make test`, `make bench`, `make docs`.
PYTHON ?= python3
VENV ?= .venv
TORCH ?= torch==2.13.0
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The training seeds beyond the shipped seed 0 that the tables evaluate, for every learned method
# (SEEDS= evaluates seed 0 only).
SEEDS ?= 1,2
MORE_SEEDS := policy=lm_sarl,sarl,sg_hdrl_l,sg_hdrl table1.seed=$(SEEDS)
# The condition of make table1 / make table2: circle (CrowdNav's identical humans) or paper (env=paper).
# Only a command-line ENV counts: sh uses an environment variable of that name for its startup file.
ifneq ($(origin ENV),command line)
ENV := circle
endif
ifeq ($(filter $(ENV),circle paper),)
$(error ENV=$(ENV): make table1 and table2 know ENV=circle and ENV=paper)
endif

.PHONY: install docs docs-serve test lint train eval bench bench-train bench-bridge bench-scenes demo table1 table1-paper table1-slurm table2 cross scenarios obstacles alpha train-unicycle kinematics sensing sil sil-driver sil-tls sil-corridor fifteen fifteen-levels fifteen-async-levels full-schedule obstacle-policy corridor-sarl certs gcs gcs-screenshot faults realtime-soak fuzz slurm-up slurm-down slurm-status clean clean-kernels

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# CPU wheel first: an unpinned torch would pull a multi-GB CUDA build.
	$(PY) -m pip install -q "$(TORCH)"
	$(PY) -m pip install -q -e ".[dev,sweep,car,docs]"
	touch $(STAMP)

# The suite on TEST_WORKERS processes (pytest-xdist), then the tests marked realtime (fleets against
# wall-clock deadlines) alone, so that the rest of the suite cannot starve them of the cores.
TEST_WORKERS ?= 2
test: $(STAMP)
	WANDB_MODE=disabled $(PY) -m pytest -q --durations=20 -n $(TEST_WORKERS) --dist worksteal -m "not realtime"
	WANDB_MODE=disabled $(PY) -m pytest -q --durations=5 -m realtime

# The documentation site (docs/, mkdocs.yml) into site/; --strict fails on a broken link, include or reference.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs serve --strict

lint: $(STAMP)
	$(PY) -m ruff check src tests docs/hooks scripts
	$(PY) -m ruff format --check src tests docs/hooks scripts

train: $(STAMP)
	$(PY) -m sgnav.train policy=sg_hdrl env.num_humans=5

eval: $(STAMP)
	$(PY) -m sgnav.eval policy=orca env.num_humans=5 eval.episodes=500 eval.seed=1000 eval.out=experiments/results/orca_circle5

# Table 1: evaluate the shipped checkpoints of every method (Hydra multirun), then build the table.
# ENV=paper: the checkpoints trained under the paper's conditions (<policy>_paper5), tested there.
ifeq ($(ENV),paper)
table1: $(STAMP)
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5
	$(if $(SEEDS),$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5 $(MORE_SEEDS))
	$(PY) -m sgnav.report table1 --condition paper --results experiments/results/paper_trained/paper --out experiments/results/paper_trained --notes experiments/sweeps/table1_paper5_notes.md
else
table1: $(STAMP)
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1
	$(if $(SEEDS),$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1 $(MORE_SEEDS))
	$(PY) -m sgnav.eval --config-dir experiments/sweeps --config-name table1 policy=sg_hdrl eval.method=sg_hdrl_paper_hp table1.run=sg_hdrl_circle5_paperhp
	$(PY) -m sgnav.report table1
endif

# The checkpoints trained under CrowdNav's conditions tested under the paper's (env=paper: diverse ORCA humans).
table1-paper: $(STAMP)
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper
	$(if $(SEEDS),$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper $(MORE_SEEDS))
	$(PY) -m sgnav.report table1 --condition paper --results experiments/results/paper --out experiments/results/paper --notes experiments/sweeps/table1_paper_notes.md

# Each method trained under one condition, tested under each: the paper-trained checkpoints under CrowdNav's
# conditions, then the 2x2 per method from these and the evaluations of make table1, table1-paper and
# table1 ENV=paper (experiments/results/cross.md).
cross: $(STAMP)
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5_circle
	$(if $(SEEDS),$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5_circle $(MORE_SEEDS))
	$(PY) -m sgnav.report cross

# What the intrinsic reward buys (issue 29): SG-HDRL with train.alpha 0, the default 0.1 and 0.5, 15-minute
# runs on both cores, each tested on the 500 test episodes (its training log and config kept beside), then
# compared (hierarchical bootstrap) and the high level's subgoals counted. ALPHA_SEEDS: the training seeds of
# every alpha; a run already evaluated is kept. The first seed's checkpoints are shipped (ALPHA_SHIPPED), so
# that the figures can be redrawn from a clean clone.
ALPHA_SEEDS ?= 0 1
ALPHA_RUNS ?= outputs/alpha
ALPHA_SHIPPED ?= experiments/checkpoints/alpha
ALPHA_FIRST := $(firstword $(ALPHA_SEEDS))
alpha: $(STAMP)
	mkdir -p $(ALPHA_SHIPPED)
	for a in 0.0 0.1 0.5; do for s in $(ALPHA_SEEDS); do \
		run=$(ALPHA_RUNS)/alpha$${a}_seed$$s; res=experiments/results/alpha/alpha$${a}_seed$$s; \
		if [ -f $$res/metrics.json ]; then echo "alpha $$a seed $$s: evaluated already, kept"; continue; fi; \
		$(PY) -m sgnav.train policy=sg_hdrl env.num_humans=5 seed=$$s train.alpha=$$a train.collector=async \
			train.time_budget_min=15 train.snapshots=true train.out=$$run || exit 1; \
		ckpt=$$run/best.pt; \
		if [ $$s = $(ALPHA_FIRST) ]; then ckpt=$(ALPHA_SHIPPED)/alpha$${a}_seed$$s.pt; cp $$run/best.pt $$ckpt || exit 1; fi; \
		$(PY) -m sgnav.eval policy=sg_hdrl checkpoint=$$ckpt env.num_humans=5 \
			eval.episodes=500 eval.seed=1000 eval.progress=false eval.out=$$res && \
		cp $$run/log.csv.gz $$res/train_log.csv.gz && cp $$run/config.yaml $$res/train_config.yaml || exit 1; \
	done; done
	$(PY) -m sgnav.report compare $(foreach a,0.1 0.0 0.5,--group 'alpha $(a)' $(foreach s,$(ALPHA_SEEDS),experiments/results/alpha/alpha$(a)_seed$(s))) \
		--out experiments/results/alpha
	$(PY) -m sgnav.report subgoals $(foreach a,0.0 0.1 0.5,--policy sg_hdrl=$(ALPHA_SHIPPED)/alpha$(a)_seed$(ALPHA_FIRST).pt --label 'alpha $(a)') \
		--out experiments/results/alpha
	$(PY) -m sgnav.report trajectories $(foreach a,0.0 0.1 0.5,--policy sg_hdrl=$(ALPHA_SHIPPED)/alpha$(a)_seed$(ALPHA_FIRST).pt) \
		--seed 1001 --out experiments/results/alpha/trajectories_seed1001.png

# The whole 4.8M-frame schedule inside the 60-minute budget (issue 29 item 2): the default recipe on both
# cores with the levels' gradient steps at once (train.collector=async train.parallel_levels=true), a seed
# no run has used; best.pt (the selection rule) on the 500 test episodes, the run's log, config and best.pt
# kept beside that evaluation (so that it can be shipped: the runs under outputs/ die with the machine), and
# which validation the rule and success alone pick from that log.
# FULL_OVERRIDES changes the recipe (say train.alpha=0.5) under its own FULL_NAME.
FULL_SEED ?= 6
FULL_NAME ?= async_levels_60min
FULL_OVERRIDES ?=
FULL_RUNS ?= outputs/full_schedule
full-schedule: $(STAMP)
	run=$(FULL_RUNS)/$(FULL_NAME)_seed$(FULL_SEED); res=experiments/results/sg_hdrl_schedule/$(FULL_NAME)_seed$(FULL_SEED); \
	$(PY) -m sgnav.train policy=sg_hdrl env.num_humans=5 seed=$(FULL_SEED) train.collector=async \
		train.parallel_levels=true train.snapshots=true train.out=$$run $(FULL_OVERRIDES) && \
	$(PY) -m sgnav.eval policy=sg_hdrl checkpoint=$$run/best.pt env.num_humans=5 \
		eval.episodes=500 eval.seed=1000 eval.progress=false eval.out=$$res && \
	cp $$run/log.csv.gz $$res/train_log.csv.gz && cp $$run/config.yaml $$res/train_config.yaml && \
	cp $$run/best.pt $$res/best.pt && \
	$(PY) -m sgnav.report pick $$res/train_log.csv.gz --margin 0.005 --out $$res/pick  # train.select_margin

# SG-HDRL trained among the pillars reading the obstacle points as static humans (issue 26: a learned
# policy that sees obstacles): env.obstacle_points=4, policy.obstacle_nodes=true, seed 7 (unused before),
# both cores, a 2.4M-frame schedule (epsilon over its first 300k, as the default) in at most 50 minutes.
# Its best.pt is shipped as experiments/checkpoints/sg_hdrl_pillars5_obstacles.pt (named for the scene, so
# OBST_ENV=corridor, the first attempt, stopped at 0.89M frames with no success, would not overwrite it).
OBST_SEED ?= 7
OBST_ENV ?= circle_pillars
OBST_RUN ?= outputs/obstacle_policy/$(OBST_ENV)_seed$(OBST_SEED)
OBST_CKPT ?= experiments/checkpoints/sg_hdrl_$(subst circle_,,$(OBST_ENV))5_obstacles
obstacle-policy: $(STAMP)
	$(PY) -m sgnav.train policy=sg_hdrl env=$(OBST_ENV) env.obstacle_points=4 policy.obstacle_nodes=true \
		seed=$(OBST_SEED) train.collector=async train.parallel_levels=true train.total_frames=2400000 \
		train.eps_fraction=0.125 train.time_budget_min=50 train.out=$(OBST_RUN) && \
	cp $(OBST_RUN)/best.pt $(OBST_CKPT).pt && cp $(OBST_RUN)/config.yaml $(OBST_CKPT).config.yaml && \
	cp $(OBST_RUN)/log.csv.gz $(OBST_CKPT).log.csv.gz

# SARL trained in the corridor reading the obstacle points (issue 26): CrowdNav's recipe (imitation of the
# ORCA robot, then TD learning) with env.obstacle_points=4 and policy.obstacle_nodes=true, CORRIDOR_MIN
# minutes, the TD schedule CORRIDOR_FRAMES long (epsilon over its first 40%); its best.pt on the 500
# corridor test episodes. Not shipped: a first look at a policy trained between walls. The 15-minute run
# came first; the 40-minute one fits its 200k frames to what 40 minutes collect at its rate (104 frames/s).
CORRIDOR_SEED ?= 0
CORRIDOR_MIN ?= 15
CORRIDOR_FRAMES ?= 200000
corridor-sarl: $(STAMP)
	run=outputs/corridor_sarl/$(CORRIDOR_MIN)min_seed$(CORRIDOR_SEED); \
	res=experiments/results/sarl_corridor_$(CORRIDOR_MIN)min_seed$(CORRIDOR_SEED); \
	nodes="env=corridor env.obstacle_points=4 policy.obstacle_nodes=true"; \
	$(PY) -m sgnav.train policy=sarl $$nodes seed=$(CORRIDOR_SEED) train.time_budget_min=$(CORRIDOR_MIN) \
		train.value.total_frames=$(CORRIDOR_FRAMES) train.progress=false train.out=$$run && \
	$(PY) -m sgnav.eval policy=sarl checkpoint=$$run/best.pt $$nodes eval.episodes=500 eval.seed=1000 \
		eval.progress=false eval.out=$$res && \
	cp $$run/log.csv.gz $$res/train_log.csv.gz && cp $$run/config.yaml $$res/train_config.yaml

# SG-HDRL in 15 minutes on both cores (issue 29 item 4), the default recipe with its schedule fitted to the
# budget: lr decays over 1.2M frames (about what both cores collect in 15 minutes) and epsilon over the
# default's 300k; each run's best.pt on the 500 test episodes and its snapshots' test-set curve.
FIFTEEN_SEEDS ?= 0 1 2
FIFTEEN_RUNS ?= outputs/fifteen
FIFTEEN_NAME ?= fitted
FIFTEEN_ARGS ?= train.total_frames=1200000 train.eps_fraction=0.25
fifteen: $(STAMP)
	for s in $(FIFTEEN_SEEDS); do \
		run=$(FIFTEEN_RUNS)/seed$$s; res=experiments/results/sg_hdrl_schedule/$(FIFTEEN_NAME)_15min_seed$$s; \
		if [ -f $$res/metrics.json ]; then echo "seed $$s: evaluated already, kept"; continue; fi; \
		$(PY) -m sgnav.train policy=sg_hdrl env.num_humans=5 seed=$$s train.collector=async train.time_budget_min=15 \
			$(FIFTEEN_ARGS) train.snapshots=true train.out=$$run || exit 1; \
		$(PY) -m sgnav.eval policy=sg_hdrl checkpoint=$$run/best.pt env.num_humans=5 \
			eval.episodes=500 eval.seed=1000 eval.progress=false eval.out=$$res && \
		cp $$run/log.csv.gz $$res/train_log.csv.gz && cp $$run/config.yaml $$res/train_config.yaml || exit 1; \
	done
	for s in $(FIFTEEN_SEEDS); do \
		$(PY) -m sgnav.report learning-curve $(FIFTEEN_RUNS)/seed$$s --episodes 500 --seed 1000 --every 3 \
			--out experiments/results/sg_hdrl_schedule/$(FIFTEEN_NAME)_15min_seed$$s || exit 1; \
	done

# The second 15-minute recipe (fixed before its runs): the two levels' updates at once as well
# (train.parallel_levels=true: 1.55x serial sync in make bench-train, against 1.34x in turn), and the schedule
# fitted to what that collects in 15 minutes: lr over 1.3M frames, epsilon over the default's first 300k.
fifteen-levels: $(STAMP)
	$(MAKE) fifteen FIFTEEN_NAME=levels FIFTEEN_RUNS=outputs/fifteen_levels \
		FIFTEEN_ARGS="train.parallel_levels=true train.total_frames=1300000 train.eps_fraction=0.23"

# The third 15-minute recipe (fixed before its runs): the 60-minute runs' own (the default 4.8M schedule, the
# levels' updates at once), stopped at 15 minutes. In their first 15 minutes (train_log.csv.gz of
# async_levels_60min_seed{3,4,6,8,9}) four of those five runs validated at >= 0.95 (0.959, 0.982, 0.979, 0.969;
# seed 6, at 1,082 frames/s, 0.857; sg_hdrl_schedule/first_15min_picks, report pick --minutes 15), where the
# fitted schedules' quicker lr decay reached 0.89-0.95.
# The rerun (fixed in its commit before the runs): the same recipe and seeds 0-2 on a machine that collects
# 2,000-2,150 frames/s (as the 60-minute runs of seeds 0-2 again did), under its own name, FIFTEEN_ASYNC_NAME=async_levels_rerun.
FIFTEEN_ASYNC_NAME ?= async_levels
fifteen-async-levels: $(STAMP)
	$(MAKE) fifteen FIFTEEN_NAME=$(FIFTEEN_ASYNC_NAME) FIFTEEN_RUNS=outputs/fifteen_$(FIFTEEN_ASYNC_NAME) \
		FIFTEEN_ARGS="train.parallel_levels=true"

# SG-HDRL on a unicycle robot (issue 27): the default recipe and budget, shipped beside the holonomic
# checkpoints; then the kinematics table: every method on every kinematics it can drive.
UNICYCLE_RUN ?= outputs/unicycle/sg_hdrl_seed0
train-unicycle: $(STAMP)
	$(PY) -m sgnav.train policy=sg_hdrl env.num_humans=5 env.robot.kinematics=unicycle seed=0 train.out=$(UNICYCLE_RUN)
	cp $(UNICYCLE_RUN)/best.pt experiments/checkpoints/sg_hdrl_circle5_unicycle.pt
	cp $(UNICYCLE_RUN)/config.yaml experiments/checkpoints/sg_hdrl_circle5_unicycle.config.yaml
	cp $(UNICYCLE_RUN)/log.csv.gz experiments/checkpoints/sg_hdrl_circle5_unicycle.log.csv.gz

kinematics: $(STAMP)
	$(PY) -m sgnav.report kinematics --policy orca $(foreach p,lm_sarl sarl sg_hdrl_l sg_hdrl,--policy $(p)=experiments/checkpoints/$(p)_circle5.pt) \
		--policy sg_hdrl=experiments/checkpoints/sg_hdrl_circle5_unicycle.pt

# The sensing table: the shipped policies, zero-shot, through limited and noisy sensors (experiments/results/sensing.md).
sensing: $(STAMP)
	$(PY) -m sgnav.report sensing

# The generalisation table: the shipped policies, zero-shot, on the new scenes (experiments/results/scenarios.md).
scenarios: $(STAMP)
	$(PY) -m sgnav.report scenarios

# The obstacles table: the learned policies reading the obstacle points in the scenes with obstacles, the shipped
# ones zero-shot and the one make obstacle-policy trains (experiments/results/obstacles.md).
obstacles: $(STAMP)
	$(PY) -m sgnav.report obstacles

# A single-node SLURM cluster on this machine (root; installs slurm-wlm and munge with apt when missing).
slurm-up:
	scripts/slurm_cluster.sh up

slurm-down:
	scripts/slurm_cluster.sh down

slurm-status:
	scripts/slurm_cluster.sh status

# Table 1's evaluations as SLURM array jobs (make slurm-up first, or point hydra.launcher at your cluster).
table1-slurm: $(STAMP)
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1 hydra/launcher=slurm hydra.launcher.cpus_per_task=1
	$(PY) -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1 hydra/launcher=slurm hydra.launcher.cpus_per_task=1 $(MORE_SEEDS)
	$(PY) -m sgnav.report table1

# Table 2: trained with 5 humans, tested on other crowds; ENV=paper: SG-HDRL and LM-SARL trained and tested
# under the paper's conditions, with 10 and 15 humans on a 5 m circle.
ifeq ($(ENV),paper)
table2: $(STAMP)
	$(PY) -m sgnav.report table2 --policy sg_hdrl=experiments/checkpoints/sg_hdrl_paper5.pt --policy lm_sarl=experiments/checkpoints/lm_sarl_paper5.pt --large 10 15 --large-radius 5 --out experiments/results/paper_trained env=paper
else
table2: $(STAMP)
	$(PY) -m sgnav.report table2
endif

demo: $(STAMP)
	$(PY) -m sgnav.report demo --episodes 100 --out experiments/results/demo

sil: $(STAMP)
	$(PY) -m sgnav.bridge role=sil checkpoint=experiments/checkpoints/sg_hdrl_circle5.pt seed=1000 out=experiments/results/sil/seed_1000

# A walled scene on the bridge: the corridor, its ORCA cars keeping off the walls, the ORCA robot (which the cars see).
sil-corridor: $(STAMP)
	$(PY) -m sgnav.bridge role=sil policy=orca env=corridor env.robot_visible=true seed=1000 \
		out=experiments/results/sil/corridor_seed_1000

# The same episode over mutual TLS with the router's access-control list (certificates in certs/, issued if missing)
sil-tls: $(STAMP)
	$(PY) -m sgnav.bridge role=sil checkpoint=experiments/checkpoints/sg_hdrl_circle5.pt seed=1000 zenoh.tls.enabled=true \
		zenoh.endpoint=tls/127.0.0.1:7447 out=experiments/results/sil/seed_1000_tls

# The ground control station on http://127.0.0.1:8080/ (beside make sil, or a fleet's router)
gcs: $(STAMP)
	$(PY) -m sgnav.bridge role=gcs

# docs/assets/screenshots/gcs.png: the station in headless chromium during its browser test (e-stop engaged)
gcs-screenshot: $(STAMP)
	SGNAV_GCS_SCREENSHOT=$(CURDIR)/docs/assets/screenshots/gcs.png $(PY) -m pytest -q -m realtime tests/bridge/test_gcs.py

# The fleet CA and a certificate per identity (router, commander, gcs, world, mocap, each car) for 127.0.0.1;
# a real fleet adds its hosts: python -m sgnav.bridge.certs --out certs --host 10.0.0.2 --identity ...
certs: $(STAMP)
	$(PY) -m sgnav.bridge.certs --out certs $(foreach i,router commander gcs world mocap robot car_0 car_1 car_2 car_3 car_4,--identity $(i))

# The same episode through the real-car path: robot -> cmd_vel -> role=driver -> MAVLink -> the world's autopilot.
sil-driver: $(STAMP)
	$(PY) -m sgnav.bridge role=sil sil.driver=mavlink checkpoint=experiments/checkpoints/sg_hdrl_circle5.pt seed=1000 out=experiments/results/sil/seed_1000_driver

faults: $(STAMP)
	mkdir -p experiments/results/bridge && rm -f experiments/results/bridge/faults.jsonl experiments/results/bridge/mocap.jsonl
	SGNAV_FAULT_TABLE=$(CURDIR)/experiments/results/bridge/faults.jsonl SGNAV_MOCAP_TABLE=$(CURDIR)/experiments/results/bridge/mocap.jsonl \
		$(PY) -m pytest -q tests/bridge/test_faults.py tests/bridge/test_driver.py tests/bridge/test_mocap.py

# pytest -m realtime RUNS times in a row beside BUSY spinning processes (about 10 min a run on 2 cores)
RUNS ?= 10
BUSY ?= 1
SOAK_OUT ?= $(CURDIR)/experiments/results/bridge/realtime_soak.jsonl
realtime-soak: $(STAMP)
	$(PY) scripts/realtime_soak.py --runs $(RUNS) --busy $(BUSY) --out $(SOAK_OUT)

# Every bridge decoder on 1M mutated payloads and random buffers (about 6 minutes on 2 cores)
fuzz: $(STAMP)
	$(PY) -m sgnav.bridge.fuzz --inputs 1000000 --out experiments/results/fuzz

bench: $(STAMP)
	mkdir -p experiments/results/bench
	$(PY) -m sgnav.bench | tee experiments/results/bench/bench.jsonl
	$(PY) -m sgnav.report bench

# The bridge's loopback command latency alone, over TCP and over mutual TLS (the bench's bridge records)
bench-bridge: $(STAMP)
	mkdir -p experiments/results/bench
	$(PY) -m sgnav.bench bench.crowds=[] bench.policies=[] bench.train_minutes=0 bench.rvo2_scenes=0 \
		bench.overhead_envs=0 bench.reference=false bench.profile=false 'bench.scenes=[]' | tee experiments/results/bench/bridge.jsonl

# The new scenes and human models alone, beside their per-scene references (pyrvo with obstacles, pysocialforce).
bench-scenes: $(STAMP)
	mkdir -p experiments/results/bench
	$(PY) -m sgnav.bench 'bench.crowds=[]' 'bench.policies=[]' bench.bridge_messages=0 bench.train_minutes=0 \
		| tee experiments/results/bench/scenes.jsonl
	$(PY) -m sgnav.report bench

# The training loops alone: frames/s, updates/s and core-seconds of sync and async collection.
bench-train: $(STAMP)
	mkdir -p experiments/results/bench
	$(PY) -m sgnav.bench 'bench.crowds=[]' 'bench.policies=[sg_hdrl,sg_hdrl_l]' 'bench.policy_batches=[]' bench.latency_repeats=20 bench.bridge_messages=0 bench.train_minutes=1.5 'bench.scenes=[]' | tee experiments/results/bench/train.jsonl
	$(PY) -m sgnav.report bench

clean: clean-kernels
	rm -rf $(VENV) outputs multirun site .pytest_cache .ruff_cache

# numba's cached kernels: a cache is dropped when its own file changes, not when a kernel it inlines from
# another file does (the step kernel inlines ORCA's, the human models' and the segments'), so after
# editing a kernel drop them all; the next call compiles them again.
clean-kernels:
	find src -path '*__pycache__*' \( -name '*.nbi' -o -name '*.nbc' \) -delete
