# What the firmware image runs (shared by the host build, which generates the data sources, and the
# cross build, which compiles them). Paths relative to the repository root.
#   TANDEM_FW_PARAMS: one parameter file per controller of the table. Add MLCM here, e.g.
#                     params/mlcm/<preset>.json, once tandem_fwgen has an emitter for "mlcm".
set(TANDEM_FW_PARAMS
    params/clme/vallery2009_level.json)
set(TANDEM_FW_INPUT data/btk_plugingait/PiG_Motion3_FF_angles.csv)
set(TANDEM_FW_EVENTS data/btk_plugingait/PiG_Motion3_FF_events.csv)

# Name of a controller's data variant: "<dir>_<stem>", e.g. clme_vallery2009_level.
function(tandem_fw_variant_name out path)
  get_filename_component(_stem ${path} NAME_WE)
  get_filename_component(_dir ${path} DIRECTORY)
  get_filename_component(_dir ${_dir} NAME)
  set(${out} ${_dir}_${_stem} PARENT_SCOPE)
endfunction()
