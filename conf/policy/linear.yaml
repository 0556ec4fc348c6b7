# The robot heads straight for its goal at v_pref, ignoring the humans.
name: linear
safety_space: null
