# Original model (Nandakumar & Wiercigroch 2013): cutting forces of eq. 2.
defaults:
  - original_schema

name: original
