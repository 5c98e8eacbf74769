# The stage model's husky (a what-if; docs/model.md): a stage holds one GPU or CPU slot for its
# whole service and the CPU is not a resource. Named `stage/husky` in a scenario. Its kernel times
# and GPU power were fitted around a saturated GPU; devices/husky.yaml is the default profile.
# Clearpath Husky A300 UGV with an onboard 13th-gen Intel Core i7 PC and an NVIDIA RTX 3090
# (24 GB GDDR6X, 350 W TGP) as the perception computer; 2-battery 25.6 V LiFePO4 pack (1024 Wh);
# 5 GHz Wi-Fi client. Host robot in the COHORT paper's testbed.
# Numbers and sources: docs/calibration.md (§N below); tags: S = sourced, D = derived, E = estimate.
# Service times are PyTorch (not TensorRT) means in seconds (calibration tables are in ms).
name: husky
description: >-
  Clearpath Husky A300 (2-battery, 1024 Wh LiFePO4) with a 13th-gen Core i7 and an
  RTX 3090 24 GB; PyTorch fp32 perception stack; 5 GHz Wi-Fi.

compute:
  gpu_slots: 1                  # E: one GPU runs one kernel at a time (docs/calibration.md §14 profile)
  vram_mb: 24576                # S: docs/calibration.md §3, RTX 3090 24 GB (vendor spec)
  vram_reserved_mb: 800         # E: CUDA context, display server and ROS nodes' GPU memory
  cpu_slots: 2                  # E: inference CPU queue beside ROS/navigation
  ram_mb: 32768                 # E: typical 32 GB configuration of the onboard PC
  cpu_base_util: 0.12           # E: ROS 2 + navigation background load
  cpu_util_per_gpu_stage: 0.10  # E: pre/post-processing per GPU stage (fast 13th-gen CPU)

stages:
  clip_text:                    # CLIP ViT-B/32 text encoder
    gpu:
      kind: lognormal
      mean_s: 0.004             # E: docs/calibration.md §14, Husky CLIP-B/32 text 4 ms (cf. §2a 2080 Ti 4 ms)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.025             # E: docs/calibration.md §14, Husky CLIP-B/32 text CPU 25 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_vision:                  # CLIP ViT-B/32 image encoder, 224 px
    gpu:
      kind: lognormal
      mean_s: 0.005             # E: docs/calibration.md §14, Husky CLIP-B/32 vision 5 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.060             # E: docs/calibration.md §14, Husky CLIP-B/32 vision CPU 60 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_classify:                # cosine similarity + softmax over prompts
    gpu:
      kind: lognormal
      mean_s: 0.0005            # E: docs/calibration.md §14, Husky CLIP classify 0.5 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.001             # E: docs/calibration.md §14, Husky CLIP classify CPU 1 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 10                 # E: embeddings and logits only (no weights)
    ram_mb: 4                   # E: embeddings and logits only (no weights)
  sam_detector:                 # Grounding DINO-T (Swin-T + BERT-base)
    gpu:
      kind: lognormal
      mean_s: 0.120             # E: docs/calibration.md §14, Husky Grounding DINO-T 120 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 4.0               # E: docs/calibration.md §14, Husky Grounding DINO-T CPU 4000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 2500               # E: docs/calibration.md §3, Grounding DINO-T runtime ~2-3 GB
    ram_mb: 700                 # E: docs/calibration.md §1, Grounding DINO-T ~0.7 GB fp32 weights
  sam_encoder:                  # SAM ViT-H image encoder
    gpu:
      kind: lognormal
      mean_s: 0.38              # D: calibrated on the paper's local Baseline (benchmarks/calibrate_baseline.py); between §14's fp16 220 ms and fp32 450 ms, i.e. mixed precision
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 25.0              # E: docs/calibration.md §14, Husky SAM-H encoder CPU 25000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 7573               # S: docs/calibration.md §3, SAM ViT-H after set_image (segment-anything #174)
    ram_mb: 2450                # E: docs/calibration.md §1, sam_vit_h checkpoint 2.56 GB (= 2441 MiB)
  sam_decoder:                  # SAM prompt encoder + mask decoder
    gpu:
      kind: lognormal
      mean_s: 0.005             # E: docs/calibration.md §14, Husky SAM decoder 5 ms (cf. §2a 4 ms)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.050             # E: docs/calibration.md §14, Husky SAM decoder CPU 50 ms (cf. §2a WASM ~50 ms)
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 100                # E: docs/calibration.md §1, ~4 M params (16 MB fp32) + activations
    ram_mb: 20                  # E: docs/calibration.md §1, ~4 M params x 4 B = 16 MB
  yolo:                         # YOLOv8-L, 640 px
    gpu:
      kind: lognormal
      mean_s: 0.018             # E: docs/calibration.md §14, Husky YOLOv8-L 18 ms PyTorch (5 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.375             # E: docs/calibration.md §14, Husky YOLOv8-L CPU 375 ms (§2c Xeon ONNX 375.2 ms)
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 1200               # E: docs/calibration.md §3, YOLOv8-L runtime ~1-1.5 GB
    ram_mb: 175                 # D: docs/calibration.md §3, YOLOv8-L 175 MB fp32 weights

power:
  cpu_idle_w: 10                # E: docs/calibration.md §14, Husky CPU idle ~10 W
  cpu_peak_w: 115               # E: docs/calibration.md §14, CPU peak 65-115 W; upper end fits Table I Baseline (~120 W compute vs paper 124 W)
  gpu_idle_w: 17                # S: docs/calibration.md §6, RTX 3090 idle ~16-18 W (third-party)
  gpu_peak_w: 91                # D: calibrated on the paper's Baseline energy (Table I, 144 Wh / 70 min = 124 W compute). The TGP is 350 W (S, §6), but the paper's Husky GPU averaged ~93 W (17 W + 22.8 % x 333 W); our FIFO model keeps the GPU ~100 % busy at the paper's success rate, so busy power is set to that mean draw
  payload_base_w: 0             # E: compute modelled by CPU/GPU terms alone (per brief)
  radio_tx_w: 2.0               # E: Wi-Fi client extra power while transmitting
  radio_rx_w: 1.0               # E: Wi-Fi client extra power while receiving
  platform_base_w: 85           # D: docs/calibration.md §5, Husky A300 standby 1024 Wh / 12 h
  motion_w_per_mps: 257.5       # D: docs/calibration.md §5, (600 W driving at 2 m/s - 85 W standby) / 2 m/s

battery:
  capacity_wh: 1024             # S: docs/calibration.md §5, Husky A300 2-battery 40 Ah x 25.6 V
  cutoff_soc: 0.05              # E: shutdown reserve
  mains_powered: false

thermal:
  ambient_c: 25                 # E: docs/calibration.md §8, R_th chosen for 25 degC ambient
  r_th_k_per_w: 0.17            # E: docs/calibration.md §8/§14, RTX 3090 desktop ~0.17 K/W
  tau_s: 90                     # E: docs/calibration.md §8/§14, 3090 tau 60-120 s
  throttle_c: 83                # S: docs/calibration.md §8, RTX 3090 target temperature 83 degC (nvidia-smi)
  slowdown_per_c: 0.015         # E: docs/calibration.md §8, "15 MHz per degC" over ~1-1.7 GHz clocks (~1-1.5 %/degC), upper end
  max_slowdown: 2.0             # E: docs/calibration.md §8, ~0.5 f_base at slowdown temperature -> 2x service time

radio:
  tx_power_dbm: 20              # E: docs/calibration.md §14, Husky tx power 20 dBm
  antenna_gain_dbi: 2           # E: typical dipole antenna

mobility:
  max_speed_mps: 2.0            # S: docs/calibration.md §5, Husky A300 max 2.0 m/s
