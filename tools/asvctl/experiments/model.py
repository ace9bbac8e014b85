"""The envelope model (docs/reproduction.md, section 3)."""

import pandas as pd


def predict(volumes):
    return pd.DataFrame()
