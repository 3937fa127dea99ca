# damprig::validation — a published rig's measured numbers, each tied to the condition of its
# experiment, run through the scene (damprig::scene) and the paper's analysis procedure.
damprig_library(validation
  SOURCES src/validation.cpp src/campaign_validation.cpp
  DEPS damprig::common
  PRIVATE_DEPS damprig::gear damprig::damper damprig::scene damprig::analysis damprig::acquisition
    nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
