# The stage model's jackal (a what-if; docs/model.md): a stage holds one GPU or CPU slot for its
# whole service and the CPU is not a resource. Named `stage/jackal` in a scenario. Its kernel times
# and GPU power were fitted around a saturated GPU; devices/jackal.yaml is the default profile.
# Clearpath Jackal UGV carrying an Intel Core i5 laptop-class computer with an NVIDIA GTX 1650 Ti
# Mobile (TU117, 1024 CUDA cores, no tensor cores, 4 GB GDDR6, 50/55 W TGP); 270 Wh 25.6 V
# lithium pack; 5 GHz Wi-Fi client. Host robot in the COHORT paper's testbed.
# SAM ViT-H does not fit in 4 GB (docs/calibration.md §3): the profile runs SAM ViT-B on the GPU.
# Numbers and sources: docs/calibration.md (§N below); tags: S = sourced, D = derived, E = estimate.
# Service times are PyTorch (not TensorRT) means in seconds (calibration tables are in ms).
name: jackal
description: >-
  Clearpath Jackal (270 Wh) with a Core i5 and a GTX 1650 Ti Mobile 4 GB; SAM ViT-H is
  infeasible on the GPU (OOM) and falls back to the CPU; 5 GHz Wi-Fi.

compute:
  gpu_slots: 1                  # E: one GPU runs one kernel at a time (docs/calibration.md §14 profile)
  vram_mb: 4096                 # S: docs/calibration.md §3, GTX 1650 Ti 4 GB (notebookcheck)
  vram_reserved_mb: 500         # E: CUDA context and ROS nodes' GPU memory
  cpu_slots: 2                  # E: inference CPU queue beside ROS/navigation
  ram_mb: 16384                 # E: typical 16 GB configuration of an i5 + 1650 Ti laptop
  cpu_base_util: 0.15           # E: ROS 2 + navigation background load on a smaller CPU
  cpu_util_per_gpu_stage: 0.20  # E: pre/post-processing per GPU stage (slower i5)

stages:
  clip_text:                    # CLIP ViT-B/32 text encoder
    gpu:
      kind: lognormal
      mean_s: 0.008             # E: docs/calibration.md §14, Jackal CLIP-B/32 text 8 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.040             # E: docs/calibration.md §14, Jackal CLIP-B/32 text CPU 40 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_vision:                  # CLIP ViT-B/32 image encoder, 224 px
    gpu:
      kind: lognormal
      mean_s: 0.012             # E: docs/calibration.md §14, Jackal CLIP-B/32 vision 12 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.100             # E: docs/calibration.md §14, Jackal CLIP-B/32 vision CPU 100 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 700                # E: docs/calibration.md §3, CLIP B/32 0.61 GB fp32 weights (D) + activations
    ram_mb: 600                 # E: docs/calibration.md §3, CLIP B/32 fp32 weights 0.61 GB
  clip_classify:                # cosine similarity + softmax over prompts
    gpu:
      kind: lognormal
      mean_s: 0.001             # E: docs/calibration.md §14, Jackal CLIP classify 1 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.002             # E: docs/calibration.md §14, Jackal CLIP classify CPU 2 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 10                 # E: embeddings and logits only (no weights)
    ram_mb: 4                   # E: embeddings and logits only (no weights)
  sam_detector:                 # Grounding DINO-T (Swin-T + BERT-base)
    gpu:
      kind: lognormal
      mean_s: 0.270             # D: calibrated on the paper's local Baseline (benchmarks/calibrate_baseline.py); §14's FLOP-scaled estimate is 600 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 8.0               # E: docs/calibration.md §14, Jackal Grounding DINO-T CPU 8000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 2500               # E: docs/calibration.md §3, Grounding DINO-T runtime ~2-3 GB
    ram_mb: 700                 # E: docs/calibration.md §1, Grounding DINO-T ~0.7 GB fp32 weights
  sam_encoder:                  # SAM image encoder: ViT-B on this 4 GB GPU (ViT-H does not fit, §3)
    gpu:
      kind: lognormal
      mean_s: 0.25              # D: calibrated on the paper's local Baseline; §14 estimates SAM-B 400 ms on the 1650 Ti. The paper's Jackal ran SAM on its GPU (Table I: 50 % GPU), which only ViT-B allows
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 8.0               # E: docs/calibration.md §14, Jackal SAM-B encoder CPU 8000 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 1500               # E: SAM ViT-B 375 MB weights (§1) plus activations
    ram_mb: 400                 # E: docs/calibration.md §1, sam_vit_b checkpoint 375 MB
  sam_decoder:                  # SAM prompt encoder + mask decoder
    gpu:
      kind: lognormal
      mean_s: 0.015             # E: docs/calibration.md §14, Jackal SAM decoder 15 ms
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.080             # E: docs/calibration.md §14, Jackal SAM decoder CPU 80 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 100                # E: docs/calibration.md §1, ~4 M params (16 MB fp32) + activations
    ram_mb: 20                  # E: docs/calibration.md §1, ~4 M params x 4 B = 16 MB
  yolo:                         # YOLOv8-L, 640 px
    gpu:
      kind: lognormal
      mean_s: 0.070             # E: docs/calibration.md §14, Jackal YOLOv8-L 70 ms PyTorch (40 ms TRT)
      cv: 0.10                  # E: docs/calibration.md §14, GPU CV
    cpu:
      kind: lognormal
      mean_s: 0.700             # E: docs/calibration.md §14, Jackal YOLOv8-L CPU 700 ms
      cv: 0.25                  # E: docs/calibration.md §14, CPU CV
    vram_mb: 1200               # E: docs/calibration.md §3, YOLOv8-L runtime ~1-1.5 GB
    ram_mb: 175                 # D: docs/calibration.md §3, YOLOv8-L 175 MB fp32 weights

power:
  cpu_idle_w: 5                 # E: docs/calibration.md §14, Jackal CPU idle ~5 W
  cpu_peak_w: 15                # E: docs/calibration.md §14, CPU peak 15-45 W; low end fits Table I Baseline (~35 W compute vs paper 30 W)
  gpu_idle_w: 4                 # E: docs/calibration.md §14, GTX 1650 Ti idle ~4 W
  gpu_peak_w: 21.5              # D: calibrated on the paper's Baseline energy (Table I, 34.9 Wh / 70 min = 30 W compute); TGP is 50/55 W (S, §6) but the paper's Jackal GPU averaged ~27 W at 50.6 % util, and our model keeps it ~100 % busy
  payload_base_w: 0             # E: compute modelled by CPU/GPU terms alone (per brief)
  radio_tx_w: 2.0               # E: Wi-Fi client extra power while transmitting
  radio_rx_w: 1.0               # E: Wi-Fi client extra power while receiving
  platform_base_w: 34           # D: docs/calibration.md §5, Jackal "basic use" 270 Wh / 8 h
  motion_w_per_mps: 50.5        # D: docs/calibration.md §5, (135 W heavy - 34 W basic) / 2 m/s

battery:
  capacity_wh: 270              # S: docs/calibration.md §5, Jackal 270 Wh lithium, 25.6 V
  cutoff_soc: 0.05              # E: shutdown reserve
  mains_powered: false

thermal:
  ambient_c: 25                 # E: docs/calibration.md §8, R_th chosen for 25 degC ambient
  r_th_k_per_w: 0.9             # E: docs/calibration.md §8/§14, 1650 Ti laptop ~0.9 K/W
  tau_s: 45                     # E: docs/calibration.md §8/§14, 1650 Ti laptop tau 30-60 s
  throttle_c: 87                # E: docs/calibration.md §14, Jackal throttle 87 degC
  slowdown_per_c: 0.015         # E: docs/calibration.md §8, "15 MHz per degC" over ~1-1.5 GHz clocks (~1-1.5 %/degC), upper end
  max_slowdown: 2.0             # E: docs/calibration.md §8, ~0.5 f_base at slowdown temperature -> 2x service time

radio:
  tx_power_dbm: 18              # E: docs/calibration.md §14, Jackal tx power 18 dBm
  antenna_gain_dbi: 2           # E: typical dipole antenna

mobility:
  max_speed_mps: 2.0            # S: docs/calibration.md §5, Jackal max 2.0 m/s
