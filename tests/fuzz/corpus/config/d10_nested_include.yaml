hw:
  include: ../../../../configs/hw/default.yaml
  energy: {include: absent.yaml}
