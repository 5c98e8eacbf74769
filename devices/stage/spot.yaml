# The stage model's spot (a what-if; docs/model.md): a stage holds one GPU or CPU slot for its
# whole service and the CPU is not a resource. Named `stage/spot` in a scenario. Its kernel times
# and GPU power were fitted around a saturated GPU; devices/spot.yaml is the default profile.
# Boston Dynamics Spot (605 Wh pack, 1.6 m/s) carrying an NVIDIA Jetson AGX Orin 64 GB payload
# (assumed; CORE I/O's exact module is not confirmed, docs/calibration.md §14) in MAXN mode:
# 12-core Arm CPU + Ampere GPU on 64 GB unified memory, up to 60 W module power; 802.11 Wi-Fi.
# Host robot in the COHORT paper's testbed. Payload (CORE I/O carrier, sensors) is a constant
# payload_base_w so compute + payload energy can reach the paper's Table I "Energy" figure.
# Numbers and sources: docs/calibration.md (§N below); tags: S = sourced, D = derived, E = estimate.
# Service times are plain PyTorch (not TensorRT) Orin means in seconds (tables are in ms).
name: spot
description: >-
  Boston Dynamics Spot (605 Wh) with a Jetson AGX Orin 64 GB payload (MAXN), PyTorch
  (non-TensorRT) perception stack; payload carrier and sensors modelled as constant power.

compute:
  gpu_slots: 1                  # E: one GPU runs one kernel at a time (docs/calibration.md §14 profile)
  vram_mb: 32768                # E: docs/calibration.md §3, AGX Orin 64 GB unified memory; half usable by the GPU
  vram_reserved_mb: 1000        # E: CUDA context, L4T desktop/ROS allocations in unified memory
  cpu_slots: 2                  # E: inference CPU queue beside ROS/Spot SDK bridge
  ram_mb: 24576                 # E: 64 GB unified - 32 GB GPU share - ~8 GB OS/ROS
  cpu_base_util: 0.10           # E: ROS 2 / Spot SDK bridge background load (locomotion runs on Spot's own body computer)
  cpu_util_per_gpu_stage: 0.20  # E: pre/post-processing per GPU stage on Arm cores

stages:
  clip_text:                    # CLIP ViT-B/32 text encoder
    gpu:
      kind: lognormal
      mean_s: 0.010             # E: docs/calibration.md §14, Spot CLIP-B/32 text 10 ms PyTorch (3 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.060             # E: docs/calibration.md §14, Spot CLIP-B/32 text CPU 60 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_vision:                  # CLIP ViT-B/32 image encoder, 224 px
    gpu:
      kind: lognormal
      mean_s: 0.015             # E: docs/calibration.md §14, Spot CLIP-B/32 vision 15 ms PyTorch (4 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.150             # E: docs/calibration.md §14, Spot CLIP-B/32 vision CPU 150 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_classify:                # cosine similarity + softmax over prompts
    gpu:
      kind: lognormal
      mean_s: 0.001             # E: docs/calibration.md §14, Spot CLIP classify 1 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.003             # E: docs/calibration.md §14, Spot CLIP classify CPU 3 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 10                 # E: embeddings and logits only (no weights)
    ram_mb: 4                   # E: embeddings and logits only (no weights)
  sam_detector:                 # Grounding DINO-T (Swin-T + BERT-base)
    gpu:
      kind: lognormal
      mean_s: 0.200             # D: calibrated on the paper's local Baseline; between §14's 300 ms PyTorch and 86 ms TensorRT
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 10.0              # E: docs/calibration.md §14, Spot Grounding DINO-T CPU 10000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 2500               # E: docs/calibration.md §3, Grounding DINO-T runtime ~2-3 GB
    ram_mb: 700                 # E: docs/calibration.md §1, Grounding DINO-T ~0.7 GB fp32 weights
  sam_encoder:                  # SAM ViT-H image encoder
    gpu:
      kind: lognormal
      mean_s: 0.34              # E: docs/calibration.md §14, Spot SAM-H encoder ~340 ms TensorRT (1200 ms PyTorch); a Jetson deployment runs TensorRT
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 60.0              # E: docs/calibration.md §14, Spot SAM-H encoder CPU 60000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 7573               # S: docs/calibration.md §3, SAM ViT-H after set_image (segment-anything #174)
    ram_mb: 2450                # E: docs/calibration.md §1, sam_vit_h checkpoint 2.56 GB (= 2441 MiB)
  sam_decoder:                  # SAM prompt encoder + mask decoder
    gpu:
      kind: lognormal
      mean_s: 0.004             # S: docs/calibration.md §14/§2b, AGX Orin decoder ~4 ms (nanosam 39-35 ms, TRT fp32; no PyTorch figure)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.100             # E: docs/calibration.md §14, Spot SAM decoder CPU 100 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 100                # E: docs/calibration.md §1, ~4 M params (16 MB fp32) + activations
    ram_mb: 20                  # E: docs/calibration.md §1, ~4 M params x 4 B = 16 MB
  yolo:                         # YOLOv8-L, 640 px
    gpu:
      kind: lognormal
      mean_s: 0.045             # E: docs/calibration.md §14, Spot YOLOv8-L 45 ms PyTorch (15 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 1.0               # E: docs/calibration.md §14, Spot YOLOv8-L CPU 1000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 1200               # E: docs/calibration.md §3, YOLOv8-L runtime ~1-1.5 GB
    ram_mb: 175                 # D: docs/calibration.md §3, YOLOv8-L 175 MB fp32 weights

power:
  cpu_idle_w: 5                 # E: docs/calibration.md §14, share of the ~8 W module idle
  cpu_peak_w: 19.6              # D: docs/calibration.md §6, 60 W module max - 40.4 W GPU rail (CPU rail 15.2 W + SoC/DRAM)
  gpu_idle_w: 3                 # E: docs/calibration.md §14, share of the ~8 W module idle
  gpu_peak_w: 40.4              # S: docs/calibration.md §6, AGX Orin MAXN GPU-rail stress test 40.4 W (user measurement)
  payload_base_w: 150           # S: docs/calibration.md §5, Spot 150 W max per payload port; chosen so compute+payload energy reaches Table I (~185 W, §13)
  radio_tx_w: 2.0               # E: Wi-Fi client extra power while transmitting
  radio_rx_w: 1.0               # E: Wi-Fi client extra power while receiving
  platform_base_w: 160          # E: docs/calibration.md §13, SoC drop x 605 Wh / 70 min (~340 W) - compute+payload (~185 W)
  motion_w_per_mps: 125.6       # D: docs/calibration.md §5, (403 W typical - 202 W standby) / 1.6 m/s

battery:
  capacity_wh: 605              # S: docs/calibration.md §5, Spot battery 605 Wh (spot-sdk about_spot.md)
  cutoff_soc: 0.05              # E: shutdown reserve
  mains_powered: false

thermal:
  ambient_c: 25                 # E: docs/calibration.md §8, R_th chosen for 25 degC ambient
  r_th_k_per_w: 1.0             # E: docs/calibration.md §8/§14, AGX Orin devkit ~1.0 K/W
  tau_s: 200                    # E: docs/calibration.md §8/§14, AGX Orin tau 120-300 s
  throttle_c: 87                # S: docs/calibration.md §8, Jetson Orin sustained Tj <= 87 degC (third-party guide)
  slowdown_per_c: 0.015         # E: docs/calibration.md §8, "15 MHz per degC" over ~1-1.5 GHz clocks (~1-1.5 %/degC), upper end
  max_slowdown: 2.0             # E: docs/calibration.md §8, ~0.5 f_base at slowdown temperature -> 2x service time

radio:
  tx_power_dbm: 18              # E: docs/calibration.md §14, Spot tx power 18 dBm
  antenna_gain_dbi: 2           # E: typical dipole antenna

mobility:
  max_speed_mps: 1.6            # S: docs/calibration.md §5, Spot max 1.6 m/s
