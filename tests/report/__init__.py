"""Tests of mddpg-report (mddpg/report/)."""
