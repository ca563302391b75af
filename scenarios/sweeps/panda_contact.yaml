# The Panda wiping a table (scenarios/panda_contact.yaml), under RMFC and the contact
# baselines of `rmfc sweep contact`: the hybrid OSC and the Jᵀ PD's impedance push, 5 mm
# into the table. `rmfc sweep panda_contact`; contact.md, contact_comparison.png.
name: panda_contact
base: panda_contact
variants:
  - {name: "Panda wipe"}
  - {name: "Panda wipe, hybrid OSC (baseline)", controller: !Osc {p_SC: [0, 0, 0.1034], wn: 70.0}}
  - {name: "Panda wipe, impedance push 5 mm, JT PD (baseline)", controller: !JtGravity {p_SC: [0, 0, 0.1034], wn: 70.0},
     contact.push_depth: 0.005}
