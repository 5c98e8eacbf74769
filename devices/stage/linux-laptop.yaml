# The stage model's linux-laptop (a what-if; docs/model.md): a stage holds one GPU or CPU slot for its
# whole service and the CPU is not a resource. Named `stage/linux-laptop` in a scenario. Its kernel times
# and GPU power were fitted around a saturated GPU; devices/linux-laptop.yaml is the default profile.
# Gigabyte Aorus 15P laptop running Linux: Intel Core i7-11800H (8 cores, 45 W) + NVIDIA RTX 3080
# Laptop GPU (8 GB, 130 W TGP); on mains power, static. Executor-only node in the COHORT
# paper's 4-device scenario. SAM ViT-H (~7.5 GB) fits only tightly in 8 GB and not together
# with Grounding DINO (docs/calibration.md §3, §14).
# Numbers and sources: docs/calibration.md (§N below); tags: S = sourced, D = derived, E = estimate.
# Service times are PyTorch (not TensorRT) means in seconds (calibration tables are in ms).
name: linux-laptop
description: >-
  Aorus 15P laptop (i7-11800H + RTX 3080 Laptop 8 GB, 130 W TGP) on mains power; static
  executor-only node; 5 GHz Wi-Fi.

compute:
  gpu_slots: 1                  # E: one GPU runs one kernel at a time (docs/calibration.md §14 profile)
  vram_mb: 8192                 # S: docs/calibration.md §3, RTX 3080 Laptop 8 GB variant (vendor spec)
  vram_reserved_mb: 500         # E: CUDA context only (display on the iGPU); leaves 7692 MiB so SAM-H fits "tight" (§14)
  cpu_slots: 2                  # E: inference CPU queue
  ram_mb: 16384                 # E: typical 16 GB configuration of the Aorus 15P
  cpu_base_util: 0.05           # E: desktop background only, no ROS navigation stack
  cpu_util_per_gpu_stage: 0.12  # E: pre/post-processing per GPU stage

stages:
  clip_text:                    # CLIP ViT-B/32 text encoder
    gpu:
      kind: lognormal
      mean_s: 0.005             # E: docs/calibration.md §14, laptop CLIP-B/32 text 5 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.030             # E: docs/calibration.md §14, laptop CLIP-B/32 text CPU 30 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_vision:                  # CLIP ViT-B/32 image encoder, 224 px
    gpu:
      kind: lognormal
      mean_s: 0.007             # E: docs/calibration.md §14, laptop CLIP-B/32 vision 7 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.070             # E: docs/calibration.md §14, laptop CLIP-B/32 vision CPU 70 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_classify:                # cosine similarity + softmax over prompts
    gpu:
      kind: lognormal
      mean_s: 0.0005            # E: docs/calibration.md §14, laptop CLIP classify 0.5 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.001             # E: docs/calibration.md §14, laptop CLIP classify CPU 1 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 10                 # E: embeddings and logits only (no weights)
    ram_mb: 4                   # E: embeddings and logits only (no weights)
  sam_detector:                 # Grounding DINO-T (Swin-T + BERT-base)
    gpu:
      kind: lognormal
      mean_s: 0.170             # E: docs/calibration.md §14, laptop Grounding DINO-T 170 ms (~0.65x a 3090)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 5.0               # E: docs/calibration.md §14, laptop Grounding DINO-T CPU 5000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 2500               # E: docs/calibration.md §3, Grounding DINO-T runtime ~2-3 GB
    ram_mb: 700                 # E: docs/calibration.md §1, Grounding DINO-T ~0.7 GB fp32 weights
  sam_encoder:                  # SAM ViT-H image encoder
    gpu:
      kind: lognormal
      mean_s: 0.65              # E: docs/calibration.md §14, laptop SAM-H encoder 650 ms (tight at 8 GB)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 30.0              # E: docs/calibration.md §14, laptop SAM-H encoder CPU 30000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 7573               # S: docs/calibration.md §3, SAM ViT-H after set_image (segment-anything #174)
    ram_mb: 2450                # E: docs/calibration.md §1, sam_vit_h checkpoint 2.56 GB (= 2441 MiB)
  sam_decoder:                  # SAM prompt encoder + mask decoder
    gpu:
      kind: lognormal
      mean_s: 0.006             # E: docs/calibration.md §14, laptop SAM decoder 6 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.050             # E: docs/calibration.md §14, laptop SAM decoder CPU 50 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 100                # E: docs/calibration.md §1, ~4 M params (16 MB fp32) + activations
    ram_mb: 20                  # E: docs/calibration.md §1, ~4 M params x 4 B = 16 MB
  yolo:                         # YOLOv8-L, 640 px
    gpu:
      kind: lognormal
      mean_s: 0.025             # E: docs/calibration.md §14, laptop YOLOv8-L 25 ms PyTorch (7 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.450             # E: docs/calibration.md §14, laptop YOLOv8-L CPU 450 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 1200               # E: docs/calibration.md §3, YOLOv8-L runtime ~1-1.5 GB
    ram_mb: 175                 # D: docs/calibration.md §3, YOLOv8-L 175 MB fp32 weights

power:
  cpu_idle_w: 5                 # E: docs/calibration.md §14, half of the laptop's ~10 W idle
  cpu_peak_w: 45                # E: docs/calibration.md §6/§14, i7-11800H 45 W TDP (Intel spec, not checked)
  gpu_idle_w: 5                 # E: docs/calibration.md §14, half of the laptop's ~10 W idle
  gpu_peak_w: 130               # S: docs/calibration.md §6, RTX 3080 Laptop in Aorus 15P 130 W TGP
  payload_base_w: 0             # E: no separate payload (per brief)
  radio_tx_w: 1.5               # E: laptop Wi-Fi extra power while transmitting
  radio_rx_w: 1.0               # E: laptop Wi-Fi extra power while receiving
  platform_base_w: 0            # S: docs/calibration.md §14, laptop platform power 0 (mains)
  motion_w_per_mps: 0           # E: static node

battery:
  capacity_wh: 99               # E: docs/calibration.md §14, laptop battery ~99 Wh (unused on mains)
  cutoff_soc: 0.05              # E: shutdown reserve
  mains_powered: true           # S: docs/calibration.md §14, laptop on mains

thermal:
  ambient_c: 25                 # E: docs/calibration.md §8, R_th chosen for 25 degC ambient
  r_th_k_per_w: 0.45            # E: docs/calibration.md §8/§14, RTX 3080 laptop ~0.45 K/W
  tau_s: 45                     # E: docs/calibration.md §8/§14, RTX 3080 laptop tau 30-60 s
  throttle_c: 87                # E: docs/calibration.md §14, laptop throttle 87 degC
  slowdown_per_c: 0.015         # E: docs/calibration.md §8, "15 MHz per degC" over ~1-1.7 GHz clocks (~1-1.5 %/degC), upper end
  max_slowdown: 2.0             # E: docs/calibration.md §8, ~0.5 f_base at slowdown temperature -> 2x service time

radio:
  tx_power_dbm: 15              # E: docs/calibration.md §14, laptop tx power 15 dBm
  antenna_gain_dbi: 2           # E: typical laptop antenna

mobility:
  max_speed_mps: 0              # S: docs/calibration.md §14, laptop static (0 m/s)
