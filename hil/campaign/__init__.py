"""Campaigns: sweeps of a scenario's values and worst-case searches, run on Dask distributed.

>>> from hil.campaign import load_campaign, run_campaign, dask_client
>>> campaign = load_campaign("campaigns/hill_start.yaml")
>>> with dask_client(workers=2) as client:
...     result = run_campaign(campaign, Path("out"), client)

The file format, the parameter paths and the margin of a check: ``docs/campaign-format.md``.
"""

from hil.campaign.executor import dask_client
from hil.campaign.loader import load_campaign, load_campaign_text
from hil.campaign.margins import check_margin
from hil.campaign.model import Campaign, Parameter
from hil.campaign.run import CampaignResult, run_campaign
from hil.campaign.variants import variant_seed
from hil.campaign.worker import VariantOutcome, run_variant

__all__ = [
    "Campaign",
    "CampaignResult",
    "Parameter",
    "VariantOutcome",
    "check_margin",
    "dask_client",
    "load_campaign",
    "load_campaign_text",
    "run_campaign",
    "run_variant",
    "variant_seed",
]
