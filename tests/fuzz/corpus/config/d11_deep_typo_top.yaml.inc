include: d11_deep_typo_base.yaml.inc
clock_mhz: 200
