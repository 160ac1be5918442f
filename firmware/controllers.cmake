# What the firmware image runs (shared by the host build, which generates the data sources, and the
# cross build, which compiles them). Paths relative to the repository root.
#   TANDEM_FW_PARAMS: one entry per controller of the table: a parameter file, or
#                     "<controller file>+<supervisor file>" for that controller behind the safety
#                     supervisor (SupervisedController, enabled after each reset).
#   TANDEM_FW_INPUT / _EVENTS: the recorded stream (angles, gait events).
#   TANDEM_FW_LOAD_PROFILE / _STANCE: the stance profile of the synthetic load cell (docs/firmware.md).
set(TANDEM_FW_PARAMS
    params/clme/vallery2009_level.json
    params/mlcm/lv2024_subject1.json
    params/mlcm/lv2024_subject2.json
    params/mlcm/lv2024_subject3.json
    params/mlcm/lv2024_subject4.json
    params/fsm/default_knee.json
    params/mlcm/lv2024_subject1.json+params/supervisor/lv2024_knee.json
    params/clme/vallery2009_level.json+params/supervisor/vallery2009_knee.json
    params/phase/schreiber2019.json
    params/phase/schreiber2019.json+params/supervisor/lv2024_knee.json)
# One-controller images for the size report (tandem_fw_<variant>.elf): one preset per method (the four
# MLCM presets differ only in their numbers), and MLCM and CLME with their supervisors.
set(TANDEM_FW_SIZE_VARIANTS
    params/clme/vallery2009_level.json
    params/mlcm/lv2024_subject1.json
    params/fsm/default_knee.json
    params/mlcm/lv2024_subject1.json+params/supervisor/lv2024_knee.json
    params/clme/vallery2009_level.json+params/supervisor/vallery2009_knee.json
    params/phase/schreiber2019.json)
set(TANDEM_FW_INPUT data/btk_plugingait/PiG_Motion3_FF_angles.csv)
set(TANDEM_FW_EVENTS data/btk_plugingait/PiG_Motion3_FF_events.csv)
set(TANDEM_FW_LOAD_PROFILE data/fukuchi2018/WBDS04walkT05_Fy1.txt)
set(TANDEM_FW_LOAD_STANCE 4)

# Name of a controller's data variant: "<dir>_<stem>", e.g. clme_vallery2009_level; a supervised
# entry "a.json+b.json" is "<variant of a>_with_<variant of b>".
function(tandem_fw_variant_name out spec)
  string(REPLACE "+" ";" _parts "${spec}")
  set(_names)
  foreach(path ${_parts})
    get_filename_component(_stem ${path} NAME_WE)
    get_filename_component(_dir ${path} DIRECTORY)
    get_filename_component(_dir ${_dir} NAME)
    list(APPEND _names ${_dir}_${_stem})
  endforeach()
  list(JOIN _names "_with_" _v)
  set(${out} ${_v} PARENT_SCOPE)
endfunction()

# The repository files an entry is generated from ("a+b" -> a;b), absolute.
function(tandem_fw_entry_files out root spec)
  string(REPLACE "+" ";" _parts "${spec}")
  set(_abs)
  foreach(path ${_parts})
    list(APPEND _abs ${root}/${path})
  endforeach()
  set(${out} ${_abs} PARENT_SCOPE)
endfunction()
