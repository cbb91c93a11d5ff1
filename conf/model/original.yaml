# Original model (Nandakumar & Wiercigroch 2013): cutting forces of eq. 2. It has no
# options (its name is the schema's default).
defaults:
  - original_schema
